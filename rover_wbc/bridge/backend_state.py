"""Values a robot backend reports: joint samples, odometry samples and their bundle.

These are what a bridge publishes (sensor_msgs/JointState and
nav_msgs/Odometry), as frozen dataclasses with read-only float64 arrays so
that a backend (the MuJoCo simulator or the EtherCAT/CAN hardware) can be
tested without ROS.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rover_wbc.exceptions import ConfigError, NonFiniteError, check_matrix, check_vector
from rover_wbc.names import ALL_JOINTS, BASE_FRAME, ODOM_FRAME

N_JOINTS = len(ALL_JOINTS)
_EYE3 = np.eye(3)
_LAST_ROW = np.array([0.0, 0.0, 0.0, 1.0])


def _stamp(value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f'stamp: expected a number of seconds, got {value!r}') from None
    if not np.isfinite(v):
        raise NonFiniteError('stamp', ((),))
    return v


@dataclasses.dataclass(frozen=True)
class JointStateSample:
    """Positions, velocities and efforts of the rover's 14 joints at one instant.

    Attributes:
        stamp: Measurement time, s.
        position: Joint positions in the order of ``rover_wbc.names.ALL_JOINTS``, rad, (14,).
        velocity: Joint velocities, rad/s, shape (14,).
        effort: Joint efforts (actuator torques), Nm, shape (14,).
    """

    stamp: float
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray

    names = ALL_JOINTS
    """Joint names of the arrays (class constant, ``ALL_JOINTS``)."""

    def __post_init__(self) -> None:
        """Validate shapes and finiteness; store read-only copies.

        Raises:
            ShapeError, NonFiniteError: On malformed arrays or stamp.
        """
        object.__setattr__(self, 'stamp', _stamp(self.stamp))
        for name in ('position', 'velocity', 'effort'):
            object.__setattr__(self, name, check_vector(name, getattr(self, name), N_JOINTS))


@dataclasses.dataclass(frozen=True)
class OdometrySample:
    """A platform pose and twist estimate, as in nav_msgs/Odometry (REP 105).

    Attributes:
        stamp: Time of the estimate, s.
        T_parent_base: Pose of ``child_frame`` in ``frame``, homogeneous (4, 4).
        twist_base: Twist of ``child_frame`` in ``child_frame`` axes: linear
            (m/s) then angular (rad/s), shape (6,).
        pose_covariance: Covariance of the pose (x, y, z, rot x, rot y, rot z)
            as in nav_msgs, shape (6, 6).
        twist_covariance: Covariance of the twist, shape (6, 6).
        frame: Parent frame id (default ``odom``).
        child_frame: Child frame id (default ``base_link``).
    """

    stamp: float
    T_parent_base: np.ndarray
    twist_base: np.ndarray
    pose_covariance: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((6, 6)))
    twist_covariance: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((6, 6)))
    frame: str = ODOM_FRAME
    child_frame: str = BASE_FRAME

    def __post_init__(self) -> None:
        """Validate shapes and finiteness; store read-only copies.

        Raises:
            ShapeError, NonFiniteError: On malformed arrays.
            ConfigError: If the pose is not a rigid transform.
        """
        object.__setattr__(self, 'stamp', _stamp(self.stamp))
        T = check_matrix('T_parent_base', self.T_parent_base, (4, 4))
        R = T[:3, :3]
        orthonormality = float(np.abs(R.T @ R - _EYE3).max())
        if orthonormality > 1e-6 or np.abs(T[3] - _LAST_ROW).max() > 1e-12:
            raise ConfigError(
                f'T_parent_base: not a rigid homogeneous transform (|RᵀR − I| = '
                f'{orthonormality:.3g}, last row {T[3].tolist()})'
            )
        object.__setattr__(self, 'T_parent_base', T)
        object.__setattr__(self, 'twist_base', check_vector('twist_base', self.twist_base, 6))
        for name in ('pose_covariance', 'twist_covariance'):
            object.__setattr__(self, name, check_matrix(name, getattr(self, name), (6, 6)))

    @classmethod
    def planar(
        cls,
        stamp: float,
        pose,
        twist_body,
        pose_covariance=None,
        twist_covariance=None,
        z: float = 0.0,
    ) -> OdometrySample:
        """Build a sample from a planar pose (x, y, θ) and body twist (vx, vy, ω).

        Args:
            stamp: Time, s.
            pose: (x, y, θ) of the base in the parent frame, m and rad.
            twist_body: (vx, vy, ω) in the base frame, m/s and rad/s.
            pose_covariance: Covariance of (x, y, θ), (3, 3), or None (zeros).
            twist_covariance: Covariance of (vx, vy, ω), (3, 3), or None (zeros).
            z: Height of the base frame in the parent frame, m.
        """
        pose = check_vector('pose', pose, 3)
        twist = check_vector('twist_body', twist_body, 3)
        c, s = np.cos(pose[2]), np.sin(pose[2])
        T = np.array(
            [[c, -s, 0.0, pose[0]], [s, c, 0.0, pose[1]], [0.0, 0.0, 1.0, z], [0, 0, 0, 1.0]]
        )
        idx = (0, 1, 5)
        pose_cov = np.zeros((6, 6))
        twist_cov = np.zeros((6, 6))
        if pose_covariance is not None:
            pose_cov[np.ix_(idx, idx)] = check_matrix('pose_covariance', pose_covariance, (3, 3))
        if twist_covariance is not None:
            twist_cov[np.ix_(idx, idx)] = check_matrix(
                'twist_covariance', twist_covariance, (3, 3)
            )
        return cls(
            stamp=stamp,
            T_parent_base=T,
            twist_base=np.array([twist[0], twist[1], 0.0, 0.0, 0.0, twist[2]]),
            pose_covariance=pose_cov,
            twist_covariance=twist_cov,
        )


@dataclasses.dataclass(frozen=True)
class BackendState:
    """Everything a backend reports in one cycle.

    Attributes:
        joints: The 14 joints' sample.
        odom: Wheel odometry (``odom`` → ``base_link``).
        ground_truth: The true base pose and twist (simulators only), or None.
    """

    joints: JointStateSample
    odom: OdometrySample
    ground_truth: OdometrySample | None = None

    def __post_init__(self) -> None:
        """Check the member types.

        Raises:
            ConfigError: If a member has the wrong type.
        """
        if not isinstance(self.joints, JointStateSample):
            raise ConfigError(f'joints: expected a JointStateSample, got {type(self.joints)}')
        if not isinstance(self.odom, OdometrySample):
            raise ConfigError(f'odom: expected an OdometrySample, got {type(self.odom)}')
        if self.ground_truth is not None and not isinstance(self.ground_truth, OdometrySample):
            raise ConfigError(
                f'ground_truth: expected an OdometrySample or None, got {type(self.ground_truth)}'
            )

    @property
    def stamp(self) -> float:
        """Measurement time of the joint sample, s."""
        return self.joints.stamp
