robot:
  urdf: ../../urdf/wmm.urdf
start:
  platform: [0.0, 0.0]
  arm: [0.0, 0.3, -1.2]
target:
  ee: [4.0, 1.0, 0.6]
simulation:
  record_every: 500
