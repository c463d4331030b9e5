"""What the simulated rover reports at one instant: measurements and ground truth."""

from __future__ import annotations

import dataclasses

import numpy as np

from rover_wbc.names import ALL_JOINTS
from rover_wbc.robot_state import PlatformMode
from rover_wbc.wheel_odometry import OdometryEstimate


@dataclasses.dataclass(frozen=True)
class PlantState:
    """Snapshot of the simulated rover (all arrays read-only float64).

    Measurements (what the real rover's sensors give; with the configured
    noise):

    Attributes:
        stamp: Simulation time, s (0 at the end of the reset's settling).
        joint_position: Positions of the 14 joints of ``ALL_JOINTS``, rad, shape (14,).
        joint_velocity: Their velocities, rad/s, shape (14,).
        joint_effort: Their actuator torques, Nm, shape (14,).
        odometry: Wheel odometry (pose in ``odom``, body twist, covariances)
            integrated from the measured steering angles and wheel rates.
        imu_linear_acceleration: Base accelerometer (specific force) in
            ``base_link``, m/s², shape (3,) (noise-free).
        imu_angular_velocity: Base gyro in ``base_link``, rad/s, shape (3,) (noise-free).

    Ground truth (for evaluation only; the real rover has none):

    Attributes:
        T_world_base: Pose of ``base_link`` in the world (= odom at reset) frame, (4, 4).
        twist_base: Twist of ``base_link`` in ``base_link``: linear (m/s) then
            angular (rad/s), shape (6,).
        pose_planar: True planar pose (x, y, θ) of ``base_link``, θ continuous
            (not wrapped), m and rad, shape (3,).
        T_world_ee: Pose of the tool frame ``j2n6s300_end_effector`` in the world, (4, 4).
        twist_ee_world: Tool frame twist, linear (m/s, of the frame origin) then
            angular (rad/s), both in world axes, shape (6,).
        wheel_normal_forces: Normal contact force on each wheel, N, shape (4,).

    Actuator internals:

    Attributes:
        steering_reference: Output of the steering servos' reference model
            (rate-limited, band-limited set point), rad, shape (4,).
        drive_mode: Current drive mode.
        safe_stopped: True while the plant executes the safe stop.
    """

    stamp: float
    joint_position: np.ndarray
    joint_velocity: np.ndarray
    joint_effort: np.ndarray
    odometry: OdometryEstimate
    imu_linear_acceleration: np.ndarray
    imu_angular_velocity: np.ndarray
    T_world_base: np.ndarray
    twist_base: np.ndarray
    pose_planar: np.ndarray
    T_world_ee: np.ndarray
    twist_ee_world: np.ndarray
    wheel_normal_forces: np.ndarray
    steering_reference: np.ndarray
    drive_mode: PlatformMode
    safe_stopped: bool

    joint_names = ALL_JOINTS
    """Names of the 14 joints, in the order of the joint arrays (class constant)."""

    @property
    def steering_angles(self) -> np.ndarray:
        """Measured steering angles φ_i, rad, shape (4,)."""
        return self.joint_position[:4]

    @property
    def wheel_rates(self) -> np.ndarray:
        """Measured wheel rates, rad/s, shape (4,)."""
        return self.joint_velocity[4:8]

    @property
    def arm_position(self) -> np.ndarray:
        """Measured arm joint angles, rad, shape (6,)."""
        return self.joint_position[8:]

    @property
    def arm_velocity(self) -> np.ndarray:
        """Measured arm joint rates, rad/s, shape (6,)."""
        return self.joint_velocity[8:]

    @property
    def arm_effort(self) -> np.ndarray:
        """Measured arm joint torques, Nm, shape (6,)."""
        return self.joint_effort[8:]
