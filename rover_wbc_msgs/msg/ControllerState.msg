# State of the whole-body controller, published every cycle (or decimated).

uint8 PHASE_TRACKING=0
uint8 PHASE_REGULATION=1
uint8 PHASE_HOLD=2
uint8 PHASE_STOPPED=3

uint8 PLATFORM_TORQUE=0
uint8 PLATFORM_VELOCITY=1

uint8 CONTROL_TASK=0
uint8 CONTROL_JOINT=1

# stamp: time of the state the controller acted on; frame_id: world frame of the poses (odom).
std_msgs/Header header

uint8 phase
uint8 platform_mode
uint8 control_mode

# Task error x~ = x - x_des (eq. 37): position m in the odom frame, then
# orientation as the rotation vector of R R_des^T, rad, in the odom frame.
float64[6] task_error

# Joint-space error q~ = q - q_des (eq. 10): x m, y m, theta rad, then arm joints rad.
float64[9] joint_error

# Velocity error s = v - v_ref (eq. 12): tangential speed m/s, then arm joint rates rad/s.
float64[7] velocity_error

# Lyapunov function V (eq. 15, 41 or 49) and its parts, J:
# kinetic 1/2 s^T M s, task (or joint) potential, null-space potential.
float64 lyapunov
float64 lyapunov_kinetic
float64 lyapunov_potential
float64 lyapunov_null_space

# Reference kinematic parameters and speed (eq. 57): lateral driving angle rad,
# curvature 1/m, tangential speed m/s; and the same estimated from the wheels.
float64 beta_ref
float64 kappa_ref
float64 v_ref
float64 beta
float64 kappa
float64 v

# End-effector pose, measured and desired, T_odom_ee.
geometry_msgs/Pose ee_pose
geometry_msgs/Pose ee_pose_desired

# Saturation flags of this cycle.
bool torque_saturated
bool v_ref_saturated
bool kappa_saturated
bool steering_rate_saturated

# Loop timing over a sliding window, s: period percentiles and maximum,
# compute time percentiles; overruns = cycles whose period exceeded 1.25 nominal periods.
float64 period_p50
float64 period_p99
float64 period_max
float64 compute_p50
float64 compute_p99
uint64 overruns
uint64 cycles
