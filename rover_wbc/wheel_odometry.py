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


_F64 = np.dtype(np.float64)
_EYE3 = read_only(np.eye(3))


def _floats(name: str, x, size: int) -> list:
    """Return ``x`` (shape ``(size,)``, finite) as a list of floats.

    Same errors as :func:`~rover_wbc.exceptions.check_vector`; a float64
    array of the right shape (the 1 kHz callers' case) skips the copy.
    """
    if type(x) is np.ndarray and x.dtype == _F64 and x.shape == (size,):
        out = x.tolist()
        if math.isfinite(sum(out)):
            return out
    # Other types, or a NaN/inf entry (or a finite sum that overflowed): full check.
    return check_vector(name, x, size).tolist()


def _scalar(name: str, x) -> float:
    """Return ``x`` as a finite float (a plain float is accepted without the generic check)."""
    if type(x) is float and math.isfinite(x):
        return x
    return check_scalar(name, x)


def _frozen_estimate(stamp, pose, twist, cov, twist_cov, distance) -> OdometryEstimate:
    """Build an OdometryEstimate from fresh arrays (read-only) without re-validation."""
    for a in (pose, twist, cov, twist_cov):
        a.flags.writeable = False
    est = object.__new__(OdometryEstimate)
    est.__dict__.update(  # frozen dataclass: bypass __setattr__ once
        stamp=stamp, pose_odom=pose, twist_body=twist, pose_covariance=cov,
        twist_covariance=twist_cov, distance=distance,
    )
    return est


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
        # The 8x3 fit of SteeringKinematics.fit_body_twist, written out per wheel. Its normal
        # matrix MᵀM does not depend on the steering angles (cos² + sin² = 1 in every row pair):
        # [[n, 0, −Σl_y], [0, n, Σl_x], [−Σl_y, Σl_x, Σ(l_x² + l_y²)]] with n = 4 wheels,
        # so its inverse (the twist covariance per unit variance) is computed once.
        lx = [float(v) for v in kinematics.l_x]
        ly = [float(v) for v in kinematics.l_y]
        self._wheels = tuple(zip(lx, ly, strict=True))
        self._radius = float(kinematics.wheel_radius)
        nw = float(len(lx))
        normal = np.array([
            [nw, 0.0, -sum(ly)],
            [0.0, nw, sum(lx)],
            [-sum(ly), sum(lx), sum(a * a + b * b for a, b in self._wheels)],
        ])
        inv = np.linalg.inv(normal)
        self._normal_inv = read_only(0.5 * (inv + inv.T))
        self._ni = tuple(self._normal_inv.ravel().tolist())
        self._dof = 2 * len(lx) - 3
        # A subclass may redefine the fit: then update() calls it (general path).
        self._fast_fit = (
            type(kinematics).fit_body_twist is SteeringKinematics.fit_body_twist
            and len(lx) == 4
        )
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
            cov = (0.0,) * 6
        else:
            c = np.array(check_matrix('covariance', covariance, (3, 3)))
            if not np.allclose(c, c.T, atol=1e-12):
                raise ConfigError('covariance: must be symmetric')
            c = (0.5 * (c + c.T)).tolist()
            cov = (c[0][0], c[0][1], c[0][2], c[1][1], c[1][2], c[2][2])
        self._x, self._y, self._th = pose.tolist()
        self._P = cov
        """Pose covariance, upper triangle (p00, p01, p02, p11, p12, p22)."""
        self._twist = (0.0, 0.0, 0.0)
        self._sigma2 = self._floor2
        self._twist_cov_unit = _EYE3
        """Twist covariance = σ²·(this): (MᵀM)⁻¹ after a fit, I after a reset."""
        self._distance = 0.0
        self._stamp = None if stamp is None else check_scalar('stamp', stamp)

    def update(self, stamp: float, steering_angles, wheel_rates) -> OdometryEstimate:
        """Integrate from the previous stamp to ``stamp`` with the measured wheels.

        The twist fitted to these measurements is taken as constant over the
        interval since the previous call (zero-order hold of the newest
        sample). The first call after construction or a reset without stamp
        only sets the time base.

        The fit is that of :meth:`SteeringKinematics.fit_body_twist`, written
        with plain floats (it runs at 1 kHz; a test checks both agree).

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
        self.advance(stamp, steering_angles, wheel_rates)
        return self.estimate

    def advance(self, stamp: float, steering_angles, wheel_rates) -> None:
        """Do what :meth:`update` does without building the estimate (read :attr:`estimate`).

        For 1 kHz callers that read the estimate less often than they integrate.

        Raises:
            ShapeError, NonFiniteError: On malformed measurements.
            ConfigError: If ``stamp`` goes backwards.
        """
        stamp = _scalar('stamp', stamp)
        if self._fast_fit:
            phi = _floats('angles', steering_angles, 4)
            self._fit(phi, _floats('wheel_rates', wheel_rates, 4))
        else:
            fit = self._kin.fit_body_twist(steering_angles, wheel_rates)
            dof = fit.residual.size - 3
            self._sigma2 = max(float(fit.residual @ fit.residual) / dof, self._floor2)
            inv = np.linalg.inv(fit.normal_matrix)
            self._twist_cov_unit = 0.5 * (inv + inv.T)
            self._twist = tuple(fit.twist_body.tolist())
        if self._stamp is None:
            self._stamp = stamp
            return
        dt = stamp - self._stamp
        if dt < 0.0:
            raise ConfigError(f'stamp: went backwards by {-dt} s ({self._stamp} -> {stamp})')
        self._stamp = stamp
        self._integrate(self._twist, dt)

    def _fit(self, phi: list, w: list) -> None:
        """Least-squares body twist of the 4 rolling and 4 no-slip rows (eq. 56); residual."""
        r = self._radius
        cs = [(math.cos(p), math.sin(p)) for p in phi]
        g0 = g1 = g2 = 0.0
        for (c, s), (lx, ly), wi in zip(cs, self._wheels, w, strict=True):
            b = r * wi
            g0 += c * b
            g1 += s * b
            g2 += (lx * s - ly * c) * b
        n = self._ni
        vx = n[0] * g0 + n[1] * g1 + n[2] * g2
        vy = n[3] * g0 + n[4] * g1 + n[5] * g2
        om = n[6] * g0 + n[7] * g1 + n[8] * g2
        rr = 0.0
        for (c, s), (lx, ly), wi in zip(cs, self._wheels, w, strict=True):
            e_roll = r * wi - (c * vx + s * vy + (lx * s - ly * c) * om)
            e_slip = -s * vx + c * vy + (lx * c + ly * s) * om
            rr += e_roll * e_roll + e_slip * e_slip
        self._twist = (vx, vy, om)
        self._sigma2 = max(rr / self._dof, self._floor2)
        self._twist_cov_unit = self._normal_inv

    def integrate_twist(self, stamp: float, twist_body) -> OdometryEstimate:
        """Integrate a known body twist (vx, vy, ω) held since the previous stamp.

        For callers that already have the twist (e.g. a simulator); same
        rules as :meth:`update`. The twist covariance is left unchanged.
        """
        stamp = _scalar('stamp', stamp)
        self._twist = tuple(_floats('twist_body', twist_body, 3))
        if self._stamp is None:
            self._stamp = stamp
            return self.estimate
        dt = stamp - self._stamp
        if dt < 0.0:
            raise ConfigError(f'stamp: went backwards by {-dt} s ({self._stamp} -> {stamp})')
        self._stamp = stamp
        self._integrate(self._twist, dt)
        return self.estimate

    def _integrate(self, twist: tuple, dt: float) -> None:
        """Exact arc update of the pose and the covariance propagation (module docstring).

        P ← F P Fᵀ + G Q Gᵀ with F = [[1, 0, −Δy], [0, 1, Δx], [0, 0, 1]] (Jacobian
        w.r.t. the previous pose), G = R(θ) ⊕ 1 and Q = diag(k_t·Δs, k_t·Δs, q_θ):
        G Q Gᵀ = Q because Q's translational block is isotropic. Written out on
        the upper triangle of P.
        """
        vx, vy, w = twist
        a = w * dt
        if abs(a) < 1e-4:  # as arc_displacement
            sa = dt * (1.0 - a * a / 6.0)
            ca = dt * a * (0.5 - a * a / 24.0)
        else:
            sa = math.sin(a) / w
            ca = (1.0 - math.cos(a)) / w
        bx = sa * vx - ca * vy
        by = ca * vx + sa * vy
        th = self._th
        c, s = math.cos(th), math.sin(th)
        dx = c * bx - s * by
        dy = s * bx + c * by
        ds = math.hypot(vx, vy) * dt
        q1 = self._k_trans * ds
        q3 = self._k_rot * ds + self._k_yaw * abs(a)
        p00, p01, p02, p11, p12, p22 = self._P
        self._P = (
            p00 - 2.0 * dy * p02 + dy * dy * p22 + q1,
            p01 - dy * p12 + dx * (p02 - dy * p22),
            p02 - dy * p22,
            p11 + 2.0 * dx * p12 + dx * dx * p22 + q1,
            p12 + dx * p22,
            p22 + q3,
        )
        self._x += dx
        self._y += dy
        self._th = th + a
        self._distance += ds

    @property
    def estimate(self) -> OdometryEstimate:
        """The current estimate (copies, read-only)."""
        p00, p01, p02, p11, p12, p22 = self._P
        return _frozen_estimate(
            float('nan') if self._stamp is None else self._stamp,
            np.array((self._x, self._y, self._th)),
            np.array(self._twist),
            np.array((p00, p01, p02, p01, p11, p12, p02, p12, p22)).reshape(3, 3),
            self._sigma2 * self._twist_cov_unit,
            self._distance,
        )
