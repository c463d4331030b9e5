# A 0.3 m square in the odom x-y plane, drawn by the end effector from wherever it is.
# relative_to: start -> positions are offsets from the start position (odom axes) and
# orientations (if given) are applied on the left of the start orientation (odom axes).
# Each side is a rest-to-rest move (zero twist and accel at every corner): with twists
# given, each segment is a quintic Hermite, i.e. a minimum-jerk move of 4 s
# (peak speed 1.875 * 0.3 m / 4 s = 0.14 m/s). The tool turns by 90 deg about odom z
# along the way and back; the null-space joints 4-6 stay at their start angles.
type: task
frame_id: odom
relative_to: start
hold_final: true
null_space_joints: [4, 5, 6]
waypoints:
  - time: 0.0
    position: [0.0, 0.0, 0.0]
    quaternion_xyzw: [0.0, 0.0, 0.0, 1.0]
    twist: [0, 0, 0, 0, 0, 0]
    accel: [0, 0, 0, 0, 0, 0]
    null_space: [0.0, 0.0, 0.0]
  - time: 4.0
    position: [0.3, 0.0, 0.0]
    quaternion_xyzw: [0.0, 0.0, 0.3826834, 0.9238795]   # 45 deg about z
    twist: [0, 0, 0, 0, 0, 0]
    accel: [0, 0, 0, 0, 0, 0]
    null_space: [0.0, 0.0, 0.0]
  - time: 8.0
    position: [0.3, 0.3, 0.0]
    quaternion_xyzw: [0.0, 0.0, 0.7071068, 0.7071068]   # 90 deg about z
    twist: [0, 0, 0, 0, 0, 0]
    accel: [0, 0, 0, 0, 0, 0]
    null_space: [0.0, 0.0, 0.0]
  - time: 12.0
    position: [0.0, 0.3, 0.0]
    quaternion_xyzw: [0.0, 0.0, 0.3826834, 0.9238795]
    twist: [0, 0, 0, 0, 0, 0]
    accel: [0, 0, 0, 0, 0, 0]
    null_space: [0.0, 0.0, 0.0]
  - time: 16.0
    position: [0.0, 0.0, 0.0]
    quaternion_xyzw: [0.0, 0.0, 0.0, 1.0]
    twist: [0, 0, 0, 0, 0, 0]
    accel: [0, 0, 0, 0, 0, 0]
    null_space: [0.0, 0.0, 0.0]
