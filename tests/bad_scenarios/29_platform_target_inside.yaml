robot:
  urdf: ../../urdf/wmm.urdf
obstacles:
  - {type: cylinder, x: 3.6, y: 1.0, radius: 0.2}
start:
  platform: [0.0, 0.0]
  arm: [0.0, 0.3, -1.2]
target:
  ee: [4.0, 1.0, 0.6]
  platform: [3.6, 1.0]
