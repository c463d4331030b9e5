# Exp. 2 of the paper (Table 1): 6-DOF Cartesian tracking with redundancy resolution by
# coordinate splitting (joints 4, 5, 6 as null space; joint 6 alone after the stop).
# H by double diagonalization (ref. [40]). Run once with platform_mode torque and once
# with velocity to compare (Fig. 12-13).
# Coordinate splitting needs joint 1 NOT parallel to the platform yaw axis when joints
# 4-6 are the null space (docs/controller.md, "Admissible split"): the default arm mount
# is tilted 45 deg forward for this reason (config/robot_description.yaml).
wbc_node:
  ros__parameters:
    control_mode: task
    platform_mode: torque
    task:
      omega_x: [0.7, 0.5, 0.5, 0.1, 0.1, 0.1]   # 1/s (x, y, z, rot x, y, z)
      k_trans: [750.0, 750.0, 750.0]             # N/m
      k_rot: [75.0, 75.0, 75.0]                  # Nm/rad
      zeta: [0.7, 0.7, 0.7, 0.7, 0.7, 0.7]
      l_ns: [0.1, 0.1, 0.1]                      # 1/s
      g_ns: [50.0, 50.0, 50.0]                   # Nm/rad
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
