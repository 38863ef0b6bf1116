robot:
  urdf: ../../urdf/wmm.urdf
start:
  platform: [0.0, 0.0]
  arm: [0.0, 0.3, -1.2]
desired_start:
  ee: [0.5, 0.2, 0.7]
target:
  ee: [4.0, 1.0, 0.6]
simulation:
  max_task_error: 0.01
