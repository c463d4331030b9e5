# Exp. 3 of the paper (Table 1): tracking with contacts (pushes on the end effector and
# the platform); lower stiffness so that platform and arm yield and recover.
# Coordinate splitting needs joint 1 NOT parallel to the platform yaw axis when joints
# 4-6 are the null space (docs/controller.md, "Admissible split"): the default arm mount
# is tilted 45 deg forward for this reason (config/robot_description.yaml).
wbc_node:
  ros__parameters:
    control_mode: task
    platform_mode: torque
    task:
      omega_x: [0.7, 0.5, 0.5, 0.3, 0.1, 0.1]   # 1/s
      k_trans: [525.0, 525.0, 525.0]             # N/m
      k_rot: [52.5, 17.5, 17.5]                  # Nm/rad
      zeta: [0.7, 0.7, 0.7, 0.7, 0.7, 0.7]
      l_ns: [0.1, 0.1, 0.1]                      # 1/s
      g_ns: [3.0, 3.0, 3.0]                      # Nm/rad
      null_space_joints: [4, 5, 6]
    regulation:
      variant: kinematic
      null_space_joint: 6
    damping:
      method: double_diagonalization
    limits:
      v_ref_max: 0.5                             # m/s
    wgc:
      model: none
