# An external wrench applied by the simulator for a while (paper Exp. 3 pushes).

# header.frame_id names the body the wrench acts on ("base_link" or
# "j2n6s300_end_effector"); force N and torque Nm are expressed in the odom
# (world) frame and act at that body's frame origin.
geometry_msgs/WrenchStamped wrench

# How long the wrench is applied, s (from receipt).
builtin_interfaces/Duration duration
