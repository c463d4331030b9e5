# One sample of a whole-body task trajectory: the end-effector pose at a time.

# Time of this point relative to TaskTrajectory.header.stamp, s.
builtin_interfaces/Duration time_from_start

# End-effector pose T_frame_ee in the trajectory's frame (TaskTrajectory.header.frame_id):
# position m, orientation unit quaternion.
geometry_msgs/Pose pose

# Optional end-effector twist in the trajectory's frame (linear m/s, angular rad/s),
# used only if has_twist.
geometry_msgs/Twist twist
bool has_twist

# Optional end-effector acceleration in the trajectory's frame (m/s^2, rad/s^2),
# used only if has_accel.
geometry_msgs/Accel accel
bool has_accel

# Optional null-space joint targets, rad, for TaskTrajectory.null_space_joint_names;
# empty = keep the current null-space reference.
float64[] null_space_positions
