# CAN bus of the Kinova Jaco2 arm: six CANopen CiA 402 drives in cyclic
# synchronous torque. Format and protocol: docs/hardware_can.md.
# Loaded by rover_wbc.hardware.can_arm.ArmBusConfig.from_yaml; every value is
# checked, the worst-case bus load included (refused above bus_load_limit).
arm_can:
  interface: socketcan            # python-can interface (socketcan, pcan, kvaser, virtual, ...)
  arm_rate_hz: 250.0              # SYNC + command rate; faster commands are down-sampled to it
  bus_load_limit: 0.70            # worst-case load accepted per bus (250 Hz here: 54.7 %)
  heartbeat_period_s: 0.010       # drives' heartbeat, written to 0x1017 (whole ms)
  heartbeat_timeout_s: 0.030      # master's heartbeat watchdog per drive (3 periods)
  master_node_id: 127             # master's own heartbeat on 0x77F
  master_heartbeat_period_s: 0.010
  drive_heartbeat_timeout_s: 0.050  # drives' consumer time for the master (0x1016)
  watchdog_period_s: 0.002        # heartbeat check period of the cycle thread
  enable_timeout_s: 1.0           # NMT start + CiA 402 enable must complete within this
  sdo_timeout_s: 0.3
  buses:
    - channel: can0
      bitrate: 1000000
      joints: [j2n6s300_joint_1, j2n6s300_joint_2, j2n6s300_joint_3,
               j2n6s300_joint_4, j2n6s300_joint_5, j2n6s300_joint_6]
  # rated_torque_nm must equal each drive's 0x6076 (checked at bring-up);
  # torque_limit_nm is at most the actuator peak: 30.5 Nm (K-75+), 6.8 Nm (K-58).
  joints:
    j2n6s300_joint_1: {node_id: 1, torque_limit_nm: 30.5, rated_torque_nm: 12.0, counts_per_rev: 1048576}
    j2n6s300_joint_2: {node_id: 2, torque_limit_nm: 30.5, rated_torque_nm: 12.0, counts_per_rev: 1048576}
    j2n6s300_joint_3: {node_id: 3, torque_limit_nm: 30.5, rated_torque_nm: 12.0, counts_per_rev: 1048576}
    j2n6s300_joint_4: {node_id: 4, torque_limit_nm: 6.8, rated_torque_nm: 3.6, counts_per_rev: 1048576}
    j2n6s300_joint_5: {node_id: 5, torque_limit_nm: 6.8, rated_torque_nm: 3.6, counts_per_rev: 1048576}
    j2n6s300_joint_6: {node_id: 6, torque_limit_nm: 6.8, rated_torque_nm: 3.6, counts_per_rev: 1048576}
