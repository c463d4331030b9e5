# wbc_node in simulation (sim_bridge): Exp. 2 gains, platform torque mode.
# Controller keys (rover_wbc.controller_config.PARAMETERS) are kept in this one block;
# node-only keys (rates, timeouts, topics) go below it.
# Coordinate splitting needs joint 1 NOT parallel to the platform yaw axis when joints
# 4-6 are the null space (docs/controller.md, "Admissible split"): the default arm mount
# is tilted 45 deg forward for this reason (config/robot_description.yaml).
wbc_node:
  ros__parameters:
    # --- controller ---
    control_mode: task
    platform_mode: torque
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
      v_ref_max: 0.5
      kappa_max: 1.5
      beta_rate_max: 1.0
      kappa_rate_max: 2.0
      steering_rate_max: 1.5
      arm_torque_max: [30.5, 30.5, 30.5, 6.8, 6.8, 6.8]
      drive_torque_max: 20.0
      wheel_rate_max: 8.0
      mode_switch_v_max: 0.05
    wgc:
      model: none
    # --- end of controller keys ---
    # --- wbc_node keys (rover_wbc/nodes/parameters.py NODE_PARAMETERS; docs/wbc_node.md) ---
    use_sim_time: true              # run on /clock from sim_bridge
    loop:
      rate: 1000.0                  # Hz (read-only)
      trigger: timer                # realtime sim; lockstep sim: -p loop.trigger:=state
      timer_clock: ros              # the loop timer follows /clock
      timing_window: 2000           # cycles in the timing percentiles
    input:
      joint_states_timeout: 2.0     # s: above sim_bridge lockstep.timeout (1 s); stamp age on /clock
      odom_timeout: 2.0             # s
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
      path: ''                      # MCAP file, e.g. /tmp/wbc_sim.mcap ('' = off)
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
