# Steering position set points for the four wheel modules (paper eq. 58).
# Published by wbc_node, executed by the steering drives (CSP on EtherCAT, or
# the simulator's steering servos).

# stamp: time the command was computed (ROS time); frame_id: unused.
std_msgs/Header header

# Steering joint names, one per entry below; rover_wbc order is
# steer_fl, steer_fr, steer_rl, steer_rr.
string[] joint_names

# Steering angle set points, rad, about each module's vertical axis,
# zero = wheel rolling along base_link x, positive counter-clockwise seen from above.
float64[] position

# Optional steering rate feed-forward, rad/s, same order; empty = none.
float64[] velocity
