# wbc_node on the rover: Exp. 2 gains with platform velocity mode (the drives' velocity
# loops reject wheel-ground forces, Remark 6), conservative limits.
# Controller keys (rover_wbc.controller_config.PARAMETERS) are kept in this one block;
# node-only keys (rates, timeouts, topics) go below it.
# Coordinate splitting needs joint 1 NOT parallel to the platform yaw axis when joints
# 4-6 are the null space (docs/controller.md, "Admissible split"): the default arm mount
# is tilted 45 deg forward for this reason (config/robot_description.yaml).
wbc_node:
  ros__parameters:
    # --- controller ---
    control_mode: task
    platform_mode: velocity
    task:
      omega_x: [0.7, 0.5, 0.5, 0.1, 0.1, 0.1]
      k_trans: [750.0, 750.0, 750.0]
      k_rot: [75.0, 75.0, 75.0]
      zeta: [0.7, 0.7, 0.7, 0.7, 0.7, 0.7]
      l_ns: [0.1, 0.1, 0.1]
      g_ns: [50.0, 50.0, 50.0]
      null_space_joints: [4, 5, 6]
    regulation:
      variant: kinematic
      null_space_joint: 6
    damping:
      method: double_diagonalization
      update_period: 1
    limits:
      v_ref_max: 0.3
      kappa_max: 1.5
      beta_rate_max: 0.8
      kappa_rate_max: 1.5
      steering_rate_max: 1.2
      arm_torque_max: [30.5, 30.5, 30.5, 6.8, 6.8, 6.8]
      drive_torque_max: 5.0          # Nm: the LRU2 wheel drives' nominal output torque (paper Sec. IV)
      wheel_rate_max: 5.0
      mode_switch_v_max: 0.02
    wgc:
      model: none
    # --- end of controller keys ---
    # --- wbc_node keys (rover_wbc/nodes/parameters.py NODE_PARAMETERS; docs/wbc_node.md) ---
    use_sim_time: false             # wall clock on the rover
    loop:
      rate: 1000.0                  # Hz (read-only)
      trigger: timer                # 1 kHz timer
      timer_clock: ros              # system time (measured best with the EventsExecutor)
      timing_window: 2000           # cycles in the timing percentiles
    input:
      joint_states_timeout: 0.05    # s (50 cycles): stamp age, and time between valid messages
      odom_timeout: 0.05            # s
      check_stamp_age: true
    frames:
      odom: odom
      base: base_link
    controller_state:
      decimation: 1                 # publish every cycle
    diagnostics:
      rate: 1.0                     # Hz
    safety:
      arm_damping: 2.0              # Nms/rad, node's own safe stop
      check_rate: 50.0              # Hz, input watchdog
    goal:
      ee_speed_max: 0.3             # m/s
      ee_angular_speed_max: 1.0     # rad/s
      platform_yaw_rate_max: 0.5    # rad/s
      pose_speed: 0.1               # m/s, goal_pose minimum-jerk peak speed
      pose_angular_speed: 0.3       # rad/s
      pose_min_duration: 1.0        # s
    recording:
      path: ''                      # MCAP file, e.g. /var/log/rover/wbc.mcap ('' = off)
      compression: none             # none | lz4 | zstd
    topics:                         # names (relative: a namespace or --ros-args -r also works)
      joint_states: joint_states
      odom: odom
      task_trajectory: task_trajectory
      joint_trajectory: joint_trajectory
      goal_pose: goal_pose
      steering_command: steering_command
      wheel_command: wheel_command
      arm_torque_command: arm_torque_command
      controller_state: controller_state
      goal_status: goal_status
    # --- end of wbc_node keys ---
