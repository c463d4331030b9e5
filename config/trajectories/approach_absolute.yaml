# Absolute waypoints in the odom frame (relative_to: none): an approach above a sample
# and down to it, tool pointing down (180 deg about odom x). Positions and times only:
# the path is a C2 cubic spline with zero velocity at both ends (boundary: clamped).
# Only valid where odom is where this file was written for; use as a format example.
type: task
frame_id: odom
relative_to: none
boundary: clamped
hold_final: true
null_space_joints: [4, 5, 6]
waypoints:
  - time: 0.0
    position: [0.90, 0.00, 0.80]
    quaternion_xyzw: [1.0, 0.0, 0.0, 0.0]
    null_space: [-1.6, 1.0, 0.0]
  - time: 5.0
    position: [1.20, 0.10, 0.60]
    quaternion_xyzw: [1.0, 0.0, 0.0, 0.0]
    null_space: [-1.6, 1.0, 0.0]
  - time: 9.0
    position: [1.30, 0.15, 0.35]
    quaternion_xyzw: [0.9961947, 0.0, 0.0, 0.0871557]   # plus 10 deg about z
    null_space: [-1.6, 1.0, 0.2]
