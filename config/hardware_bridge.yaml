# hardware_bridge on the rover: the EtherCAT wheel modules and the CAN arm behind the
# bridge topics (joint_states, odom, steering_command, wheel_command, arm_torque_command).
# See docs/hardware_bridge.md. Bus details live in the two files referenced below;
# relative paths are looked up in the working directory, then in share/rover_wbc/.
hardware_bridge:
  ros__parameters:
    ethercat:
      config: config/ethercat_bus.yaml   # slaves, PDOs, scaling, limits, start-up SDOs
      interface: ''                      # NIC of the EtherCAT master; '' = the file's
    arm_can:
      config: config/arm_can.yaml        # interface, channel(s), bit rate, arm rate, drives
    robot_description: ''                # geometry YAML; '' = built-in default (as wbc_node)
    state_rate: 1000.0                   # Hz: joint_states/odom and the watchdog check
    diagnostics_period: 1.0              # s (and at once on every new fault)
    reset_timeout: 10.0                  # s, longest wait of ~/reset
    watchdog:
      timeout: 0.05                      # s without a fresh command on any channel -> safe stop
      auto_resume: false                 # must stay false on hardware: only ~/resume leaves it
    arm_hold:                            # the arm's safe hold: tau = g(q) + K (q_hold - q) - D qd
      stiffness: [100.0, 100.0, 100.0, 20.0, 20.0, 20.0]   # Nm/rad
      damping: [10.0, 10.0, 10.0, 1.0, 1.0, 1.0]           # Nm s/rad
      gravity_compensation: true
