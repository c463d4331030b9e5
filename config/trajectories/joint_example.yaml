# Joint-space trajectory of the 9 generalized coordinates (x, y, theta, eta1..eta6).
# relative_to: start -> positions are offsets from the measured start configuration;
# platform x, y offsets are in the platform frame at the start (x forward).
# Cubic spline, zero velocity at both ends. The platform drives 0.5 m forward while
# turning 0.3 rad; arm joint 1 swings 0.4 rad out and back.
type: joint
frame_id: odom
relative_to: start
hold_final: true
names: [platform_x, platform_y, platform_theta,
        j2n6s300_joint_1, j2n6s300_joint_2, j2n6s300_joint_3,
        j2n6s300_joint_4, j2n6s300_joint_5, j2n6s300_joint_6]
waypoints:
  - time: 0.0
    positions: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  - time: 6.0
    positions: [0.25, 0.02, 0.15, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0]
  - time: 12.0
    positions: [0.5, 0.07, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
