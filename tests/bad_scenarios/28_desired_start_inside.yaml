robot:
  urdf: ../../urdf/wmm.urdf
obstacles:
  - {type: cylinder, x: 1.9, y: 1.0, radius: 0.3}
start:
  platform: [0.0, 0.0]
  arm: [0.0, 0.3, -1.2]
desired_start:
  ee: [2.0, 1.0, 0.5]
  platform: [1.4, 0.7]
target:
  ee: [4.0, 1.0, 0.6]
