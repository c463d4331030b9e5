# A whole-body task trajectory from a mission planner: time-stamped end-effector
# poses; the controller computes the platform motion itself (implicit coordination).

# frame_id: frame of every pose and twist in `points` (e.g. "odom");
# stamp: start time of the trajectory (ROS time); zero = start on receipt.
std_msgs/Header header

# Points with strictly increasing time_from_start; at least one.
TaskTrajectoryPoint[] points

# Names of the arm joints that the null-space targets refer to
# (default when empty: j2n6s300_joint_4 .. j2n6s300_joint_6).
string[] null_space_joint_names

# True: after the last point, regulate to the final pose (paper Sec. III.C).
# False: after the last point, hold the platform and the current arm pose.
bool hold_final
