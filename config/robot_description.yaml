# Rover geometry for rover_wbc (rover_wbc.description.RoverGeometry.from_yaml).
# SI units, angles in rad. Frame base_link: x forward, y left, z up, origin at
# the platform reference point (centre of the chassis box).
# These are plausible LRU2-like defaults, NOT the real rover's numbers (which
# are not public). Keys not listed take the same defaults; unknown keys are
# rejected. See docs/robot_description.md.

platform_mass: 42.0              # kg, chassis only (wheel modules and arm extra)
platform_size: [0.60, 0.40, 0.15]  # m, chassis box (x, y, z), centred on base_link
platform_inertia: null           # kg m^2 principal (Ixx, Iyy, Izz); null = solid box

wheel_positions:                 # m, steering-axis positions (l_x, l_y) in base_link
  fl: [0.35, 0.30]
  fr: [0.35, -0.30]
  rl: [-0.35, 0.30]
  rr: [-0.35, -0.30]
wheel_radius: 0.10               # m
wheel_width: 0.08                # m
wheel_module_mass: 2.0           # kg per module (half steering link, half wheel)
wheel_axle_height: 0.25          # m, axle below the base_link origin

steering_range: [-1.75, 1.75]    # rad (about +-100.3 deg; >= pi wide for the wheel flip)
steering_rate_limit: 1.5         # rad/s
steering_torque_limit: 30.0      # Nm
drive_torque_limit: 20.0         # Nm per wheel
wheel_rate_limit: 8.0            # rad/s (0.8 m/s at r = 0.1 m)

arm_mount_xyz: [0.20, 0.0, 0.075]  # m, Jaco2 base frame in base_link (on the chassis top)
arm_mount_rpy: [0.0, 0.785398, 0.0]  # rad, URDF roll-pitch-yaw: tilted 45 deg forward (see docs)
