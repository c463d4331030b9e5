"""Values exchanged between the controller and whatever runs it.

:class:`RobotState` is what a bridge measures, :class:`WholeBodyCommand` what
the controller sends back, :class:`ControllerDiagnostics` what it reports about
itself. All three are frozen dataclasses holding read-only float64 arrays; the
ROS node converts messages to and from them at its edges only, and the
experiments and tests use them without ROS.

Coordinates follow the paper (Section II): q = (x, y, θ, η1..η6) with the
platform pose in the odom frame and the arm joint angles; wheel order is
fl, fr, rl, rr (:mod:`rover_wbc.names`).
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from rover_wbc.exceptions import check_vector

N_Q = 9
"""Number of generalized coordinates n = 3 + 6."""
N_V = 7
"""Number of constraint-consistent velocities n - r = 7 (v and η̇)."""
N_WHEELS = 4
N_ARM = 6


class PlatformMode(enum.Enum):
    """How the wheel drives are commanded (paper Section III.A.3)."""

    TORQUE = 'torque'
    """Drive torques from the whole-body torque law (eq. 10 / 37 / 47)."""
    VELOCITY = 'velocity'
    """Wheel rates from v_ref; arm torques by eq. 33 (eq. 27-35)."""


class ControlMode(enum.Enum):
    """Which tracking law runs."""

    TASK = 'task'
    """End-effector tracking with redundancy resolution (eq. 37, 40, 45-53)."""
    JOINT = 'joint'
    """Joint-space tracking of q = (x, y, θ, η) (eq. 10-11)."""


class Phase(enum.Enum):
    """Controller phase, as reported in the state message."""

    TRACKING = 'tracking'
    """A time-varying reference is being tracked."""
    REGULATION = 'regulation'
    """The reference has stopped: ϕ_ref locked, end point regulated (Sec. III.C)."""
    HOLD = 'hold'
    """Holding a fixed pose (start-up, hold service, no goal yet)."""
    STOPPED = 'stopped'
    """Safe stop: drives zero, steering holding, arm damping only."""


def _frozen(name: str, value, size: int) -> np.ndarray:
    return check_vector(name, value, size)


@dataclasses.dataclass(frozen=True)
class RobotState:
    """Measured state of the rover at one instant.

    Attributes:
        stamp: Measurement time in s (ROS or simulation time).
        q: Generalized coordinates, shape (9,): x_odom_base (m), y_odom_base
            (m), θ_odom_base (rad), then the six arm joint angles (rad).
        q_dot: Their time derivatives, shape (9,): platform velocity in the
            odom frame (m/s, m/s, rad/s), then arm joint rates (rad/s).
        steering_angles: Measured steering angles φ_i, shape (4,), rad.
        wheel_rates: Measured wheel rolling rates, shape (4,), rad/s.
        arm_efforts: Measured arm joint torques, shape (6,), Nm.
    """

    stamp: float
    q: np.ndarray
    q_dot: np.ndarray
    steering_angles: np.ndarray
    wheel_rates: np.ndarray
    arm_efforts: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(N_ARM))

    def __post_init__(self) -> None:
        """Validate shapes and finiteness; store read-only float64 copies."""
        if not np.isfinite(self.stamp):
            from rover_wbc.exceptions import NonFiniteError

            raise NonFiniteError('stamp', ((0,),))
        object.__setattr__(self, 'stamp', float(self.stamp))
        object.__setattr__(self, 'q', _frozen('q', self.q, N_Q))
        object.__setattr__(self, 'q_dot', _frozen('q_dot', self.q_dot, N_Q))
        object.__setattr__(
            self, 'steering_angles', _frozen('steering_angles', self.steering_angles, N_WHEELS)
        )
        object.__setattr__(self, 'wheel_rates', _frozen('wheel_rates', self.wheel_rates, N_WHEELS))
        object.__setattr__(self, 'arm_efforts', _frozen('arm_efforts', self.arm_efforts, N_ARM))

    @property
    def twist_body(self) -> np.ndarray:
        """Platform twist (vx, vy, ω) in the base_link frame, shape (3,)."""
        c, s = np.cos(self.q[2]), np.sin(self.q[2])
        vx_odom, vy_odom, omega = self.q_dot[:3]
        return np.array([c * vx_odom + s * vy_odom, -s * vx_odom + c * vy_odom, omega])


@dataclasses.dataclass(frozen=True)
class WholeBodyCommand:
    """One cycle's actuator commands.

    Attributes:
        steering_angles: Steering position set points φ_i, shape (4,), rad.
        steering_rates: Steering rate feed-forward dφ_i/dt, shape (4,), rad/s.
        platform_mode: Whether the drives take torques or rates.
        wheel_torques: Drive torques, shape (4,), Nm (zero in velocity mode).
        wheel_rates: Wheel rate set points, shape (4,), rad/s (in torque mode
            the rates that v_ref implies, for information).
        arm_torques: Arm joint torques, shape (6,), Nm.
        saturated: True if any limit clipped this command.
    """

    steering_angles: np.ndarray
    steering_rates: np.ndarray
    platform_mode: PlatformMode
    wheel_torques: np.ndarray
    wheel_rates: np.ndarray
    arm_torques: np.ndarray
    saturated: bool = False

    def __post_init__(self) -> None:
        """Validate shapes and finiteness; store read-only float64 copies."""
        for name, size in (
            ('steering_angles', N_WHEELS),
            ('steering_rates', N_WHEELS),
            ('wheel_torques', N_WHEELS),
            ('wheel_rates', N_WHEELS),
            ('arm_torques', N_ARM),
        ):
            object.__setattr__(self, name, _frozen(name, getattr(self, name), size))
        object.__setattr__(self, 'platform_mode', PlatformMode(self.platform_mode))
        object.__setattr__(self, 'saturated', bool(self.saturated))

    @classmethod
    def safe_stop(
        cls, steering_angles: np.ndarray, platform_mode: PlatformMode = PlatformMode.VELOCITY
    ) -> WholeBodyCommand:
        """Return the safe-stop command: steering holds, drives zero, arm torques zero.

        The caller adds arm damping (if any) itself; this is the command that
        is always finite and always within every limit.
        """
        zeros4 = np.zeros(N_WHEELS)
        return cls(
            steering_angles=steering_angles,
            steering_rates=zeros4,
            platform_mode=platform_mode,
            wheel_torques=zeros4,
            wheel_rates=zeros4,
            arm_torques=np.zeros(N_ARM),
            saturated=False,
        )
