# Exp. 1 of the paper (Table 1): platform-only joint-space tracking (eq. 10-11, 59-61).
# ROS 2 parameter file for wbc_node; keys are rover_wbc.controller_config.PARAMETERS.
# The arm is held by the arm part of the joint-space law: give a joint reference whose
# arm entries are constant (the held configuration); eq. 10-11 is then a joint PD hold
# with gains Omega_m (1/s) and K_m (Nm/rad) below. H is the scalar rule
# H = 2 zeta sqrt(S^T K m) with m = 42 kg (Section IV.B).
wbc_node:
  ros__parameters:
    control_mode: joint
    platform_mode: torque
    joint:
      omega: [0.1, 0.1, 0.1, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]        # 1/s (x, y, theta, arm 1-6)
      k: [1500.0, 1500.0, 150.0, 40.0, 40.0, 40.0, 8.0, 8.0, 8.0]  # N/m, N/m, Nm/rad, Nm/rad
      zeta: 0.5
    damping:
      method: scalar
      mass: 42.0                                                   # kg
    limits:
      v_ref_max: 0.5                                               # m/s
    wgc:
      model: none
