"""Wheel odometry: the platform pose in the odom frame from steering angles and wheel rates.

Each update fits the body twist (vx, vy, ω) to the measured steering angles
and wheel rates by least squares (:meth:`SteeringKinematics.body_twist_from_wheels`)
and integrates it exactly over the sample interval, assuming the twist is
constant over the interval (the platform moves on a circular arc, or a straight
line when ω = 0).

Covariance model (documented choice, not identified on the real rover): the
pose covariance is propagated with the Jacobian of the exact arc update and
grows like a random walk in the distance travelled,
``Q = diag(k_trans·|Δs|, k_trans·|Δs|, k_rot·|Δs| + k_yaw·|Δθ|)`` in the body
frame at the start of the interval (|Δs| path length, m; |Δθ| heading change,
rad). With the defaults (k_trans = 4e-4 m, k_rot = 1e-4 rad²/m,
k_yaw = 1e-3 rad) the position standard deviation after 1 m of straight
driving is 2 cm, the heading one 0.6°. The twist covariance is the
least-squares covariance of the fit, with the residual variance floored at
``twist_noise_floor``² (m/s)².

The heading θ is integrated continuously (not wrapped), so a controller
comparing it with a reference sees no 2π jumps.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from rover_wbc.exceptions import ConfigError, check_matrix, check_scalar, check_vector, read_only
from rover_wbc.steering_kinematics import SteeringKinematics


@dataclasses.dataclass(frozen=True, eq=False)
class OdometryEstimate:
    """Platform pose and twist estimate from wheel odometry.

    Attributes:
        stamp: Time of the estimate, s (the caller's clock).
        pose_odom: Platform pose (x, y, θ) of ``base_link`` in ``odom``, m and
            rad (θ continuous, not wrapped), shape (3,).
        twist_body: Body twist (vx, vy, ω) of ``base_link`` in ``base_link``,
            m/s and rad/s, shape (3,).
        pose_covariance: Covariance of ``pose_odom``, shape (3, 3).
        twist_covariance: Covariance of ``twist_body``, shape (3, 3).
        distance: Path length travelled since the last reset, m.
    """

    stamp: float
    pose_odom: np.ndarray
    twist_body: np.ndarray
    pose_covariance: np.ndarray
    twist_covariance: np.ndarray
    distance: float


def arc_displacement(twist_body, dt: float) -> np.ndarray:
    """Exact displacement (dx, dy, dθ) in the start body frame for a constant twist.

    Integrates ``ṗ = R(θ)·(vx, vy)``, ``θ̇ = ω`` over ``dt`` from θ = 0:
    ``dx = (sin(ωt) vx − (1 − cos(ωt)) vy)/ω``, ``dy = ((1 − cos(ωt)) vx + sin(ωt) vy)/ω``,
    with the series expansion for small ω·dt.

    Args:
        twist_body: (vx, vy, ω), m/s and rad/s, shape (3,).
        dt: Interval, s.

    Returns:
        (dx, dy, dθ), m and rad, shape (3,).
    """
    vx, vy, w = (float(c) for c in twist_body)
    a = w * dt
    if abs(a) < 1e-4:
        # sin(a)/w and (1 − cos a)/w to O(a^4)
        s = dt * (1.0 - a * a / 6.0)
        c = dt * a * (0.5 - a * a / 24.0)
    else:
        s = math.sin(a) / w
        c = (1.0 - math.cos(a)) / w
    return np.array([s * vx - c * vy, c * vx + s * vy, a])


class WheelOdometry:
    """Integrates the wheel-measured body twist into the platform pose in ``odom``.

    Args:
        kinematics: Steering kinematics of the rover (wheel positions, radius).
        k_trans: Translational random-walk coefficient, m²/m = m.
        k_rot: Heading random-walk coefficient per distance, rad²/m.
        k_yaw: Heading random-walk coefficient per heading change, rad²/rad.
        twist_noise_floor: Lower bound of the residual standard deviation of
            the twist fit, m/s.
    """

    def __init__(
        self,
        kinematics: SteeringKinematics,
        k_trans: float = 4e-4,
        k_rot: float = 1e-4,
        k_yaw: float = 1e-3,
        twist_noise_floor: float = 0.005,
    ) -> None:
        """Start at the origin of ``odom`` with zero covariance; see the class docstring."""
        if not isinstance(kinematics, SteeringKinematics):
            raise ConfigError(
                f'kinematics: expected a SteeringKinematics, got {type(kinematics).__name__}'
            )
        coefs = {
            'k_trans': k_trans,
            'k_rot': k_rot,
            'k_yaw': k_yaw,
            'twist_noise_floor': twist_noise_floor,
        }
        for name, value in coefs.items():
            if check_scalar(name, value) < 0.0:
                raise ConfigError(f'{name}: must be >= 0, got {value}')
        self._kin = kinematics
        self._k_trans = float(k_trans)
        self._k_rot = float(k_rot)
        self._k_yaw = float(k_yaw)
        self._floor2 = float(twist_noise_floor) ** 2
        self._stamp: float | None = None
        self.reset()

    def reset(
        self, pose_odom=(0.0, 0.0, 0.0), covariance=None, stamp: float | None = None
    ) -> None:
        """Set the pose (x, y, θ) in ``odom`` and its covariance (default zero).

        Args:
            pose_odom: New pose, m and rad, shape (3,).
            covariance: New pose covariance, shape (3, 3), symmetric; None for zero.
            stamp: Time of the new pose, s; None keeps the time base unset so
                that the next :meth:`update` call only sets it.

        Raises:
            ShapeError, NonFiniteError, ConfigError: On invalid input.
        """
        pose = check_vector('pose_odom', pose_odom, 3)
        if covariance is None:
            cov = np.zeros((3, 3))
        else:
            cov = np.array(check_matrix('covariance', covariance, (3, 3)))
            if not np.allclose(cov, cov.T, atol=1e-12):
                raise ConfigError('covariance: must be symmetric')
        self._pose = np.array(pose)
        self._cov = cov
        self._twist = np.zeros(3)
        self._twist_cov = np.eye(3) * self._floor2
        self._distance = 0.0
        self._stamp = None if stamp is None else check_scalar('stamp', stamp)

    def update(self, stamp: float, steering_angles, wheel_rates) -> OdometryEstimate:
        """Integrate from the previous stamp to ``stamp`` with the measured wheels.

        The twist fitted to these measurements is taken as constant over the
        interval since the previous call (zero-order hold of the newest
        sample). The first call after construction or a reset without stamp
        only sets the time base.

        Args:
            stamp: Time of the measurements, s; must not decrease.
            steering_angles: Measured steering angles, rad, shape (4,).
            wheel_rates: Measured wheel rates, rad/s, shape (4,).

        Returns:
            The new estimate.

        Raises:
            ShapeError, NonFiniteError: On malformed measurements.
            ConfigError: If ``stamp`` goes backwards.
        """
        stamp = check_scalar('stamp', stamp)
        fit = self._kin.fit_body_twist(steering_angles, wheel_rates)
        dof = fit.residual.size - 3
        sigma2 = max(float(fit.residual @ fit.residual) / dof, self._floor2)
        self._twist = np.array(fit.twist_body)
        self._twist_cov = sigma2 * np.linalg.inv(fit.normal_matrix)
        if self._stamp is None:
            self._stamp = stamp
            return self.estimate
        dt = stamp - self._stamp
        if dt < 0.0:
            raise ConfigError(f'stamp: went backwards by {-dt} s ({self._stamp} -> {stamp})')
        self._stamp = stamp
        self._integrate(self._twist, dt)
        return self.estimate

    def integrate_twist(self, stamp: float, twist_body) -> OdometryEstimate:
        """Integrate a known body twist (vx, vy, ω) held since the previous stamp.

        For callers that already have the twist (e.g. a simulator); same
        rules as :meth:`update`. The twist covariance is left unchanged.
        """
        stamp = check_scalar('stamp', stamp)
        twist = check_vector('twist_body', twist_body, 3)
        self._twist = np.array(twist)
        if self._stamp is None:
            self._stamp = stamp
            return self.estimate
        dt = stamp - self._stamp
        if dt < 0.0:
            raise ConfigError(f'stamp: went backwards by {-dt} s ({self._stamp} -> {stamp})')
        self._stamp = stamp
        self._integrate(self._twist, dt)
        return self.estimate

    def _integrate(self, twist: np.ndarray, dt: float) -> None:
        d_body = arc_displacement(twist, dt)
        th = self._pose[2]
        c, s = math.cos(th), math.sin(th)
        dx = c * d_body[0] - s * d_body[1]
        dy = s * d_body[0] + c * d_body[1]
        # Jacobian of the pose update w.r.t. the previous pose.
        F = np.array([[1.0, 0.0, -dy], [0.0, 1.0, dx], [0.0, 0.0, 1.0]])
        ds = math.hypot(twist[0], twist[1]) * dt
        dth = abs(d_body[2])
        q_body = np.diag(
            [self._k_trans * ds, self._k_trans * ds, self._k_rot * ds + self._k_yaw * dth]
        )
        G = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self._cov = F @ self._cov @ F.T + G @ q_body @ G.T
        self._pose = self._pose + np.array([dx, dy, d_body[2]])
        self._distance += ds

    @property
    def estimate(self) -> OdometryEstimate:
        """The current estimate (copies, read-only)."""
        cov = 0.5 * (self._cov + self._cov.T)
        return OdometryEstimate(
            stamp=float('nan') if self._stamp is None else self._stamp,
            pose_odom=read_only(self._pose.copy()),
            twist_body=read_only(self._twist.copy()),
            pose_covariance=read_only(cov),
            twist_covariance=read_only(0.5 * (self._twist_cov + self._twist_cov.T)),
            distance=self._distance,
        )
