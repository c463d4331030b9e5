# Exp. 3 style reference (paper Section IV.C.2): the end effector moves along odom x
# at -5 cm/s. 2 s smooth speed ramps at both ends (the segments are quintic Hermite:
# twists and accelerations given), 40 s in total, 1.9 m. Orientation constant.
type: task
frame_id: odom
relative_to: start
hold_final: true
waypoints:
  - time: 0.0
    position: [0.0, 0.0, 0.0]
    twist: [0.0, 0, 0, 0, 0, 0]
    accel: [0.0, 0, 0, 0, 0, 0]
  - time: 2.0
    position: [-0.05, 0.0, 0.0]
    twist: [-0.05, 0, 0, 0, 0, 0]
    accel: [0.0, 0, 0, 0, 0, 0]
  - time: 38.0
    position: [-1.85, 0.0, 0.0]
    twist: [-0.05, 0, 0, 0, 0, 0]
    accel: [0.0, 0, 0, 0, 0, 0]
  - time: 40.0
    position: [-1.9, 0.0, 0.0]
    twist: [0.0, 0, 0, 0, 0, 0]
    accel: [0.0, 0, 0, 0, 0, 0]
