# Exp. 2 style periodic end-effector motion (paper Fig. 10), one period, coarse.
# Generated from rover_wbc.trajectories.paper_trajectories.exp2_cartesian(period=20,
# n_periods=1, ramp_time=2.5, knot_spacing=2.5) and rounded; positions are offsets from
# the start pose in odom axes (relative_to: start), orientation kept (no quaternion given).
# Peak speed about 0.14 m/s; ends 10 cm above the start and regulates there.
type: task
frame_id: odom
relative_to: start
hold_final: true
waypoints:
  - time: 0.0
    position: [0.0, 0.0, 0.0]
    twist: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    accel: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  - time: 2.5
    position: [0.17221, 0.01522, 0.00625]
    twist: [0.13061, 0.02404, 0.005, 0.0, 0.0, 0.0]
    accel: [-0.017, 0.01824, 0.0, 0.0, 0.0, 0.0]
  - time: 5.0
    position: [0.41575, 0.12346, 0.01875]
    twist: [0.0541, 0.05805, 0.005, 0.0, 0.0, 0.0]
    accel: [-0.04103, 0.00755, 0.0, 0.0, 0.0, 0.0]
  - time: 7.5
    position: [0.41575, 0.27654, 0.03125]
    twist: [-0.0541, 0.05805, 0.005, 0.0, 0.0, 0.0]
    accel: [-0.04103, -0.00755, 0.0, 0.0, 0.0, 0.0]
  - time: 10.0
    position: [0.17221, 0.38478, 0.04375]
    twist: [-0.13061, 0.02404, 0.005, 0.0, 0.0, 0.0]
    accel: [-0.017, -0.01824, 0.0, 0.0, 0.0, 0.0]
  - time: 12.5
    position: [-0.17221, 0.38478, 0.05625]
    twist: [-0.13061, -0.02404, 0.005, 0.0, 0.0, 0.0]
    accel: [0.017, -0.01824, 0.0, 0.0, 0.0, 0.0]
  - time: 15.0
    position: [-0.41575, 0.27654, 0.06875]
    twist: [-0.0541, -0.05805, 0.005, 0.0, 0.0, 0.0]
    accel: [0.04103, -0.00755, 0.0, 0.0, 0.0, 0.0]
  - time: 17.5
    position: [-0.41575, 0.12346, 0.08125]
    twist: [0.0541, -0.05805, 0.005, 0.0, 0.0, 0.0]
    accel: [0.04103, 0.00755, 0.0, 0.0, 0.0, 0.0]
  - time: 20.0
    position: [-0.17221, 0.01522, 0.09375]
    twist: [0.13061, -0.02404, 0.005, 0.0, 0.0, 0.0]
    accel: [0.017, 0.01824, 0.0, 0.0, 0.0, 0.0]
  - time: 22.5
    position: [0.0, 0.0, 0.1]
    twist: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    accel: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
