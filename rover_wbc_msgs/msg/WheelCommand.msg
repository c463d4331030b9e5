# Drive commands for the four wheels: torque or angular rate
# (platform torque mode or platform velocity mode, paper Sec. III.A.3).

uint8 MODE_TORQUE=0
uint8 MODE_VELOCITY=1

# stamp: time the command was computed (ROS time); frame_id: unused.
std_msgs/Header header

# MODE_TORQUE: `torque` is applied; MODE_VELOCITY: `velocity` is tracked by the
# drives' internal velocity loop.
uint8 mode

# Drive joint names, one per entry; rover_wbc order is drive_fl, drive_fr, drive_rl, drive_rr.
string[] joint_names

# Drive torques at the wheel axle, Nm, positive = wheel rolling forward when
# steering angle is zero. Used in MODE_TORQUE (may be empty otherwise).
float64[] torque

# Wheel rolling rates, rad/s, same sign convention. Used in MODE_VELOCITY
# (in MODE_TORQUE it carries the rates v_ref implies, for information, or is empty).
float64[] velocity
