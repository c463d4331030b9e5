"""Names shared by every part of rover_wbc: joints, frames and wheel order.

One place for the strings that the robot description, the controller, the
simulator and the hardware bridge must agree on. Wheel order everywhere is
front-left, front-right, rear-left, rear-right.
"""

WHEELS = ('fl', 'fr', 'rl', 'rr')
"""Wheel module suffixes, in the order used by every array of per-wheel values."""

STEER_JOINTS = tuple(f'steer_{w}' for w in WHEELS)
"""Steering joints (revolute about the module's vertical axis), rad."""

DRIVE_JOINTS = tuple(f'drive_{w}' for w in WHEELS)
"""Wheel drive joints (continuous about the wheel axle), rad."""

ARM_JOINTS = tuple(f'j2n6s300_joint_{i}' for i in range(1, 7))
"""Kinova Jaco2 (j2n6s300) arm joints, base to wrist."""

ALL_JOINTS = STEER_JOINTS + DRIVE_JOINTS + ARM_JOINTS
"""The 14 joints a bridge reports in sensor_msgs/JointState, in this order."""

PLATFORM_COORDS = ('platform_x', 'platform_y', 'platform_theta')
"""Platform pose coordinates as joint names (for trajectory_msgs/JointTrajectory)."""

GENERALIZED_COORDS = PLATFORM_COORDS + ARM_JOINTS
"""The n = 9 generalized coordinates q = (x, y, θ, η1..η6) of the paper."""

BASE_FRAME = 'base_link'
"""Platform reference frame: at the platform reference point, z up, x forward."""

EE_FRAME = 'j2n6s300_end_effector'
"""End-effector (tool) frame of the arm."""

ODOM_FRAME = 'odom'
"""World-fixed frame in which wheel odometry and task trajectories are given."""
