# Joint torque commands for the six Kinova Jaco2 arm joints.

# stamp: time the command was computed (ROS time); frame_id: unused.
std_msgs/Header header

# Arm joint names, j2n6s300_joint_1 .. j2n6s300_joint_6.
string[] joint_names

# Joint torques, Nm, positive about each joint's axis (URDF convention).
float64[] effort
