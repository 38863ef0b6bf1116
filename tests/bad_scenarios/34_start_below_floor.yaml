# The arm's start posture drives its tool into the floor.
robot:
  urdf: ../../urdf/wmm.urdf
start:
  platform: [0.0, 0.0]
  arm: [0.0, -0.9, -0.5]
target:
  ee: [3.0, 1.0, 0.6]
