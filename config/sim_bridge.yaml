# Parameters of the sim_bridge node (MuJoCo rover standing in for the hardware).
# Use:  sim_bridge --ros-args --params-file config/sim_bridge.yaml
# docs/simulation.md explains every parameter; these are the defaults.
sim_bridge:
  ros__parameters:
    # Time: 'realtime' (wall-clock paced) or 'lockstep' (each step waits for
    # the three commands stamped with the last state's time).
    time_mode: realtime
    control_period: 0.001        # s, command hold and state sample period
    substeps: 1                  # physics steps per control period (dt <= 1 ms)
    real_time_factor: 1.0        # realtime: simulated s per wall s
    state_rate: 1000.0           # Hz, joint_states and odom (realtime; lockstep: every step)
    clock_rate: 1000.0           # Hz, /clock (realtime; lockstep: every step)
    ground_truth_rate: 100.0     # Hz, ground_truth/odom (0: off)
    lockstep:
      timeout: 1.0               # s wall time, then step with the safe stop and warn
    watchdog:
      timeout: 0.1               # s, commands older than this -> safe stop
      auto_resume: true          # leave the safe stop when commands are fresh again
    # Terrain preset 'rigid' or 'soil'. Flat 'terrain.<field>' keys override
    # single values of the preset (left out: the preset's value), e.g.
    #   terrain.friction: 0.6            # Coulomb mu
    #   terrain.contact_timeconst: 0.05  # s, contact softness
    #   terrain.rolling_resistance: 0.08 # c_rr
    #   terrain.grouser_count: 12
    #   terrain.grouser_torque_amplitude: 0.5  # Nm
    #   terrain.grouser_force_amplitude: 10.0  # N
    terrain: rigid
    steering:
      bandwidth: 8.0             # Hz, -3 dB bandwidth of the steering servo model
      rate_limit: 0.0            # rad/s, 0: the robot description's limit (1.5 rad/s)
    drive:
      mode: velocity             # before the first wheel command: torque | velocity
      velocity_gain: 20.0        # Nm s/rad, drive rate loop P gain
      integral_gain: 200.0       # Nm/rad, drive rate loop I gain
    noise:
      joint_position: 0.0        # rad, std
      joint_velocity: 0.0        # rad/s, std
      joint_effort: 0.0          # Nm, std
    seed: 0
    settle_time: 0.5             # s the rover settles before t = 0
    initial:
      base_pose: [0.0, 0.0, 0.0]  # x, y (m), theta (rad) in odom
      arm_q: [5.323254218582705, 2.050761871093337, 0.6544984694978736, 4.2062434973063345, 1.4486232791552935, 1.3089969389957472]  # READY_ARM_Q (rover_wbc/description/jaco2.py)
      steering: [0.0, 0.0, 0.0, 0.0]
    viewer: false                # MuJoCo viewer (only with a display)
