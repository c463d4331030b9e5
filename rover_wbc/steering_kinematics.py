"""Steering kinematics of the four-wheel steered platform (paper eq. 56 to 58).

Notation (docs/robot_description.md has the frames and sign conventions):

* ϕ = (β, κ): lateral driving angle β (rad, direction of the platform
  reference point's velocity in ``base_link``) and path curvature κ (1/m).
* v: speed along the platform path (m/s), signed.
* Body twist (eq. 57): ``twist_body = (vx, vy, ω) = σ_body(β, κ)·v`` with
  ``σ_body = (cos β, sin β, κ)``.
* Wheel i sits at (l_x,i, l_y,i) in ``base_link``; its contact point moves,
  per unit v, with ``c_i = (cos β − κ l_y,i, sin β + κ l_x,i)`` (body frame).
* Steering angle (eq. 58, four-quadrant): ``φ_i = atan2(c_i,y, c_i,x)``, or
  ``φ_i ± π`` with the rolling direction reversed ("flipped" wheel) when that
  keeps the angle inside the steering range.
* Signed rolling factor ``ρ_i = (cos φ_i, sin φ_i)·c_i`` (= ±‖c_i‖): wheel i
  rolls with ``v·ρ_i / r`` rad/s.
* Constraint matrix (eq. 56): row i of A is
  ``(−sin φ_i, cos φ_i, l_x,i cos φ_i + l_y,i sin φ_i)``; ``A(φ(ϕ))·σ_body(ϕ) = 0``.

Branch selection and hysteresis: among the in-range candidates ``φ_raw + kπ``
the one closest to the previous steering angle is kept. With a steering range
wider than π the two branches overlap on a band of width ``range − π``, so a
wheel flips only when its current branch leaves the range, and flips back only
after the angle has crossed the whole band: no flip-flop at the range ends.

Wheel at the instantaneous centre of rotation (‖c_i‖ < ``icr_tolerance``):
its direction is undefined and its rolling speed is zero, so the previous
steering angle is held (0 rad when there is none) and its steering rate is 0.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from rover_wbc.description.rover_geometry import RoverGeometry
from rover_wbc.exceptions import (
    ConfigError,
    InfeasibleError,
    check_scalar,
    check_vector,
    read_only,
)
from rover_wbc.names import WHEELS

_N_WHEELS = len(WHEELS)
_TWO_PI = 2.0 * math.pi


@dataclasses.dataclass(frozen=True, eq=False)
class SteeringSolution:
    """Steering angles realising a kinematic configuration ϕ = (β, κ) (eq. 58).

    Attributes:
        angles: Steering angles φ_i, rad, shape (4,), inside the steering range.
        flips: +1.0 for a wheel on the eq. 58 branch, −1.0 for a wheel turned
            by ±π (rolling direction reversed), shape (4,).
        rolling: Signed rolling factors ρ_i (contact-point speed along the
            wheel's rolling direction per unit v, dimensionless), shape (4,).
        held: True for a wheel at the instantaneous centre of rotation whose
            previous angle was held, shape (4,).
        beta: Lateral driving angle β, rad.
        kappa: Curvature κ, 1/m.
    """

    angles: np.ndarray
    flips: np.ndarray
    rolling: np.ndarray
    held: np.ndarray
    beta: float
    kappa: float


@dataclasses.dataclass(frozen=True, eq=False)
class DriveTorques:
    """Drive torques realising a platform generalized force τ_v.

    Attributes:
        torques: Wheel drive torques τ_w,i, Nm, shape (4,).
        scale: Factor ≤ 1 applied to all four torques to respect the drive
            torque limit (1.0 when not saturated).
        saturated: True when the limit forced ``scale < 1``.
        tau_v_achieved: Generalized force Σ τ_w,i ρ_i / r actually produced, N.
    """

    torques: np.ndarray
    scale: float
    saturated: bool
    tau_v_achieved: float


@dataclasses.dataclass(frozen=True)
class KinematicParameters:
    """Kinematic configuration and speed recovered from a body twist.

    Attributes:
        beta: Lateral driving angle β, rad, in (−π, π].
        kappa: Curvature κ, 1/m.
        v: Signed path speed v, m/s.
        held: True when the translational speed was below the threshold and
            (β, κ) were kept from the previous values (v → 0 policy).
    """

    beta: float
    kappa: float
    v: float
    held: bool


@dataclasses.dataclass(frozen=True, eq=False)
class TwistFit:
    """Least-squares body twist fitted to steering angles and wheel rates.

    Attributes:
        twist_body: (vx, vy, ω) in ``base_link``, m/s and rad/s, shape (3,).
        residual: Residuals of the 4 rolling and 4 no-slip equations, m/s, shape (8,).
        normal_matrix: MᵀM of the stacked 8×3 system, shape (3, 3); the twist
            covariance is σ²·(MᵀM)⁻¹ for a measurement variance σ² (m/s)².
    """

    twist_body: np.ndarray
    residual: np.ndarray
    normal_matrix: np.ndarray


def _wrap(a: float) -> float:
    """Wrap an angle to (−π, π]."""
    a = math.fmod(a + math.pi, _TWO_PI)
    if a <= 0.0:
        a += _TWO_PI
    return a - math.pi


class SteeringKinematics:
    """Steering kinematics of the platform (eq. 56 to 58) for a given geometry.

    Args:
        geometry: Wheel positions, wheel radius, steering range and drive
            torque limit are taken from it.
        icr_tolerance: ‖c_i‖ below which wheel i counts as being at the
            instantaneous centre of rotation (dimensionless, per unit v).
        speed_tolerance: Translational speed, m/s, below which
            :meth:`parameters_from_twist` keeps the previous (β, κ).
    """

    def __init__(
        self,
        geometry: RoverGeometry,
        icr_tolerance: float = 1e-6,
        speed_tolerance: float = 1e-4,
    ) -> None:
        """Store the geometry's wheel data; see the class docstring."""
        if not isinstance(geometry, RoverGeometry):
            raise ConfigError(
                f'geometry: expected a RoverGeometry, got {type(geometry).__name__}'
            )
        icr_tolerance = check_scalar('icr_tolerance', icr_tolerance)
        speed_tolerance = check_scalar('speed_tolerance', speed_tolerance)
        if icr_tolerance <= 0.0 or speed_tolerance <= 0.0:
            raise ConfigError(
                f'icr_tolerance and speed_tolerance must be > 0, got '
                f'{icr_tolerance}, {speed_tolerance}'
            )
        self._geometry = geometry
        self._lx = tuple(p[0] for p in geometry.wheel_positions)
        self._ly = tuple(p[1] for p in geometry.wheel_positions)
        self._radius = geometry.wheel_radius
        self._lo, self._hi = geometry.steering_range
        self._icr_tol = icr_tolerance
        self._speed_tol = speed_tolerance
        self.l_x = read_only(np.array(self._lx))
        """Steering-axis x positions l_x,i in ``base_link``, m, shape (4,)."""
        self.l_y = read_only(np.array(self._ly))
        """Steering-axis y positions l_y,i in ``base_link``, m, shape (4,)."""

    @property
    def geometry(self) -> RoverGeometry:
        """The rover geometry."""
        return self._geometry

    @property
    def wheel_radius(self) -> float:
        """Wheel radius r, m."""
        return self._radius

    # --- velocity transformation (eq. 57) and S(q, ϕ) -----------------------------

    @staticmethod
    def sigma_body(beta: float, kappa: float) -> np.ndarray:
        """Body-frame twist per unit v, σ_body = (cos β, sin β, κ) (eq. 57), shape (3,)."""
        beta = check_scalar('beta', beta)
        kappa = check_scalar('kappa', kappa)
        return read_only(np.array([math.cos(beta), math.sin(beta), kappa]))

    @staticmethod
    def sigma(theta: float, beta: float, kappa: float) -> np.ndarray:
        """World-frame platform velocity per unit v, (cos(θ+β), sin(θ+β), κ), shape (3,).

        Args:
            theta: Platform heading θ in the world (odom) frame, rad.
            beta: Lateral driving angle β, rad.
            kappa: Curvature κ, 1/m.
        """
        a = check_scalar('theta', theta) + check_scalar('beta', beta)
        kappa = check_scalar('kappa', kappa)
        return read_only(np.array([math.cos(a), math.sin(a), kappa]))

    @staticmethod
    def velocity_map(q, phi) -> np.ndarray:
        """S(q, ϕ) = blockdiag(σ(θ, β, κ), I6), shape (9, 7): q̇ = S·(v, η̇) (eq. 4, 57).

        Args:
            q: Generalized coordinates (x, y, θ, η1..η6), shape (9,); only θ is used.
            phi: Kinematic parameters (β, κ), shape (2,).
        """
        q = check_vector('q', q, 9)
        phi = check_vector('phi', phi, 2)
        a = q[2] + phi[0]
        S = np.zeros((9, 7))
        S[0, 0] = math.cos(a)
        S[1, 0] = math.sin(a)
        S[2, 0] = phi[1]
        S[3:, 1:] = np.eye(6)
        return read_only(S)

    @staticmethod
    def velocity_map_derivative(q, phi, q_dot, phi_dot) -> np.ndarray:
        """Ṡ(q, ϕ, q̇, ϕ̇) = blockdiag(σ̇, 0), shape (9, 7).

        ``σ̇ = (−sin(θ+β)(θ̇+β̇), cos(θ+β)(θ̇+β̇), κ̇)``.

        Args:
            q: Generalized coordinates, shape (9,); only θ is used.
            phi: Kinematic parameters (β, κ), shape (2,).
            q_dot: Generalized velocities, shape (9,); only θ̇ is used, rad/s.
            phi_dot: (β̇, κ̇), shape (2,), rad/s and 1/(m·s).
        """
        q = check_vector('q', q, 9)
        phi = check_vector('phi', phi, 2)
        q_dot = check_vector('q_dot', q_dot, 9)
        phi_dot = check_vector('phi_dot', phi_dot, 2)
        a = q[2] + phi[0]
        a_dot = q_dot[2] + phi_dot[0]
        S_dot = np.zeros((9, 7))
        S_dot[0, 0] = -math.sin(a) * a_dot
        S_dot[1, 0] = math.cos(a) * a_dot
        S_dot[2, 0] = phi_dot[1]
        return read_only(S_dot)

    # --- steering angles (eq. 58) ------------------------------------------------

    def contact_directions(self, beta: float, kappa: float) -> np.ndarray:
        """Contact-point velocities per unit v, c_i, in ``base_link``, shape (4, 2)."""
        beta = check_scalar('beta', beta)
        kappa = check_scalar('kappa', kappa)
        cb, sb = math.cos(beta), math.sin(beta)
        return read_only(
            np.array([[cb - kappa * ly, sb + kappa * lx] for lx, ly in zip(
                self._lx, self._ly, strict=True)])
        )

    def steering_angles(self, beta: float, kappa: float, previous=None) -> SteeringSolution:
        """Steering angles for ϕ = (β, κ) (eq. 58), with wheel flipping and hysteresis.

        Args:
            beta: Lateral driving angle β, rad.
            kappa: Curvature κ, 1/m.
            previous: Previous (commanded or measured) steering angles, rad,
                shape (4,), or None. Each wheel takes the in-range branch
                closest to its previous angle; without previous angles, the
                branch closest to 0 rad.

        Returns:
            The steering solution (angles within the steering range).

        Raises:
            ShapeError, NonFiniteError: On malformed input.
        """
        beta = check_scalar('beta', beta)
        kappa = check_scalar('kappa', kappa)
        prev = None if previous is None else check_vector('previous', previous, _N_WHEELS)
        cb, sb = math.cos(beta), math.sin(beta)
        lo, hi = self._lo, self._hi
        eps = 1e-12
        angles = np.empty(_N_WHEELS)
        flips = np.empty(_N_WHEELS)
        rolling = np.empty(_N_WHEELS)
        held = np.zeros(_N_WHEELS, dtype=bool)
        for i in range(_N_WHEELS):
            cx = cb - kappa * self._ly[i]
            cy = sb + kappa * self._lx[i]
            norm = math.hypot(cx, cy)
            ref = 0.0 if prev is None else float(prev[i])
            if norm < self._icr_tol:
                # Wheel at the ICR: direction undefined, hold the previous angle.
                a = min(max(ref, lo), hi)
                angles[i] = a
                rho = math.cos(a) * cx + math.sin(a) * cy
                rolling[i] = rho
                flips[i] = 1.0 if rho >= 0.0 else -1.0
                held[i] = True
                continue
            raw = math.atan2(cy, cx)
            best = None
            best_dist = math.inf
            best_k = 0
            for k in (-2, -1, 0, 1, 2):
                cand = raw + k * math.pi
                if cand < lo - eps or cand > hi + eps:
                    continue
                dist = abs(cand - ref)
                if dist < best_dist - 1e-12 or (abs(dist - best_dist) <= 1e-12 and k % 2 == 0):
                    best, best_dist, best_k = cand, dist, k
            if best is None:  # cannot happen with a range at least pi wide
                raise InfeasibleError(
                    f'steering wheel {WHEELS[i]}: no branch of {raw:.6f} rad + k*pi inside '
                    f'[{lo}, {hi}]'
                )
            best = min(max(best, lo), hi)
            angles[i] = best
            flip = -1.0 if best_k % 2 else 1.0
            flips[i] = flip
            rolling[i] = flip * norm
        return SteeringSolution(
            angles=read_only(angles),
            flips=read_only(flips),
            rolling=read_only(rolling),
            held=read_only(held),
            beta=beta,
            kappa=kappa,
        )

    def steering_rates(
        self,
        beta: float,
        kappa: float,
        beta_dot: float,
        kappa_dot: float,
        solution: SteeringSolution | None = None,
    ) -> np.ndarray:
        """Steering angle rates φ̇_i from (β, κ, β̇, κ̇), rad/s, shape (4,).

        Time derivative of eq. 58: with ``N = sin β + l_x κ`` and
        ``D = cos β − l_y κ``, ``φ̇ = (D·Ṅ − N·Ḋ) / (N² + D²)``. A flipped
        wheel (φ + π) has the same rate. Wheels at the ICR (held, see
        ``solution`` or ‖c_i‖ < icr_tolerance) get 0.

        Args:
            beta: β, rad.
            kappa: κ, 1/m.
            beta_dot: β̇, rad/s.
            kappa_dot: κ̇, 1/(m·s).
            solution: The steering solution for (β, κ), used for its held
                flags; optional.
        """
        beta = check_scalar('beta', beta)
        kappa = check_scalar('kappa', kappa)
        beta_dot = check_scalar('beta_dot', beta_dot)
        kappa_dot = check_scalar('kappa_dot', kappa_dot)
        cb, sb = math.cos(beta), math.sin(beta)
        rates = np.empty(_N_WHEELS)
        for i in range(_N_WHEELS):
            n = sb + self._lx[i] * kappa
            d = cb - self._ly[i] * kappa
            n2 = n * n + d * d
            if n2 < self._icr_tol**2 or (solution is not None and solution.held[i]):
                rates[i] = 0.0
                continue
            n_dot = cb * beta_dot + self._lx[i] * kappa_dot
            d_dot = -sb * beta_dot - self._ly[i] * kappa_dot
            rates[i] = (d * n_dot - n * d_dot) / n2
        return read_only(rates)

    # --- constraints (eq. 56) ----------------------------------------------------

    def constraint_matrix(self, angles) -> np.ndarray:
        """Nonholonomic constraint matrix A(φ) on the body twist (eq. 56), shape (4, 3).

        Row i: ``(−sin φ_i, cos φ_i, δ_i)`` with ``δ_i = l_x,i cos φ_i + l_y,i sin φ_i``;
        ``A·(vx, vy, ω) = 0`` for a twist without lateral wheel slip.

        Args:
            angles: Steering angles φ_i, rad, shape (4,).
        """
        phi = check_vector('angles', angles, _N_WHEELS)
        c, s = np.cos(phi), np.sin(phi)
        return read_only(np.column_stack([-s, c, self.l_x * c + self.l_y * s]))

    def rolling_matrix(self, angles) -> np.ndarray:
        """Map from body twist to wheel contact speeds along the rolling directions, (4, 3).

        Row i: ``(cos φ_i, sin φ_i, l_x,i sin φ_i − l_y,i cos φ_i)``; times the
        twist gives r·(wheel rate i), m/s.

        Args:
            angles: Steering angles φ_i, rad, shape (4,).
        """
        phi = check_vector('angles', angles, _N_WHEELS)
        c, s = np.cos(phi), np.sin(phi)
        return read_only(np.column_stack([c, s, self.l_x * s - self.l_y * c]))

    # --- wheels: rates and torques ------------------------------------------------

    def wheel_rates(self, v: float, solution: SteeringSolution) -> np.ndarray:
        """Wheel angular rates v·ρ_i / r, rad/s, shape (4,) (sign included for flips).

        Args:
            v: Path speed, m/s.
            solution: Steering solution for the current (β, κ).
        """
        v = check_scalar('v', v)
        return read_only(solution.rolling * (v / self._radius))

    def drive_torques(self, tau_v: float, solution: SteeringSolution) -> DriveTorques:
        """Least-norm split of the platform generalized force τ_v into drive torques.

        Power balance ``τ_v·v = Σ τ_w,i·ω_i`` with ``ω_i = v ρ_i / r`` gives
        ``τ_v = Σ τ_w,i ρ_i / r``; its least-norm solution is
        ``τ_w,i = r ρ_i τ_v / Σ_j ρ_j²``. If a torque exceeds the drive torque
        limit, all four are scaled by the same factor (the direction of the
        force is kept; ``saturated`` is set).

        Args:
            tau_v: Generalized force along v, N.
            solution: Steering solution for the current (β, κ).
        """
        tau_v = check_scalar('tau_v', tau_v)
        rho = solution.rolling
        denom = float(rho @ rho)
        if denom < 1e-12:
            raise InfeasibleError(
                'drive_torques: all rolling factors vanish; no wheel can produce tau_v'
            )
        torques = rho * (self._radius * tau_v / denom)
        peak = float(np.max(np.abs(torques)))
        limit = self._geometry.drive_torque_limit
        scale = 1.0
        if peak > limit:
            scale = limit / peak
            torques = torques * scale
        return DriveTorques(
            torques=read_only(torques),
            scale=scale,
            saturated=scale < 1.0,
            tau_v_achieved=float(torques @ rho) / self._radius,
        )

    # --- inverse kinematics: from measurements -----------------------------------

    def body_twist_from_wheels(self, angles, wheel_rates) -> np.ndarray:
        """Least-squares body twist (vx, vy, ω) from steering angles and wheel rates.

        Stacks the rolling equations ``rolling_matrix(φ)·twist = r·ω_wheel``
        and the no-lateral-slip equations ``A(φ)·twist = 0`` (eq. 56), 8×3, and
        solves them in the least-squares sense (all rows in m/s).

        Args:
            angles: Measured steering angles, rad, shape (4,).
            wheel_rates: Measured wheel rates, rad/s, shape (4,).

        Returns:
            ``twist_body = (vx, vy, ω)`` in ``base_link``, m/s and rad/s, shape (3,).
        """
        return self.fit_body_twist(angles, wheel_rates).twist_body

    def fit_body_twist(self, angles, wheel_rates) -> TwistFit:
        """Least-squares fit of the body twist, with residual and normal matrix.

        See :meth:`body_twist_from_wheels`; the residual and the normal matrix
        let a caller estimate the twist covariance.

        Args:
            angles: Measured steering angles, rad, shape (4,).
            wheel_rates: Measured wheel rates, rad/s, shape (4,).
        """
        phi = check_vector('angles', angles, _N_WHEELS)
        w = check_vector('wheel_rates', wheel_rates, _N_WHEELS)
        c, s = np.cos(phi), np.sin(phi)
        M = np.empty((2 * _N_WHEELS, 3))
        M[:_N_WHEELS, 0] = c
        M[:_N_WHEELS, 1] = s
        M[:_N_WHEELS, 2] = self.l_x * s - self.l_y * c
        M[_N_WHEELS:, 0] = -s
        M[_N_WHEELS:, 1] = c
        M[_N_WHEELS:, 2] = self.l_x * c + self.l_y * s
        b = np.zeros(2 * _N_WHEELS)
        b[:_N_WHEELS] = self._radius * w
        MtM = M.T @ M
        twist = np.linalg.solve(MtM, M.T @ b)
        return TwistFit(
            twist_body=read_only(twist),
            residual=read_only(b - M @ twist),
            normal_matrix=read_only(MtM),
        )

    def parameters_from_twist(
        self, twist_body, previous: tuple | None = None
    ) -> KinematicParameters:
        """Recover (β, κ, v) from a body twist (inverse of eq. 57).

        ``|v| = ‖(vx, vy)‖``; of the two equivalent solutions (β, v) and
        (β + π, −v) the one whose β is closer to the previous β is returned
        (no β jump of π when the platform reverses); ``κ = ω / v``.

        v → 0 policy: when ‖(vx, vy)‖ < ``speed_tolerance`` the direction of
        motion is undefined (and a pure rotation on the spot has no finite κ,
        Assumption 1 of the paper fails), so the previous (β, κ) are kept
        (0, 0 without previous values) and v is the projection of (vx, vy) on
        (cos β, sin β). No NaN is produced.

        Args:
            twist_body: (vx, vy, ω) in ``base_link``, shape (3,).
            previous: Previous (β, κ), or None.
        """
        t = check_vector('twist_body', twist_body, 3)
        if previous is None:
            beta_prev, kappa_prev = 0.0, 0.0
        else:
            beta_prev, kappa_prev = check_vector('previous', previous, 2)
        vx, vy, omega = float(t[0]), float(t[1]), float(t[2])
        speed = math.hypot(vx, vy)
        if speed < self._speed_tol:
            b = float(beta_prev)
            return KinematicParameters(
                beta=_wrap(b),
                kappa=float(kappa_prev),
                v=vx * math.cos(b) + vy * math.sin(b),
                held=True,
            )
        beta_fwd = _wrap(math.atan2(vy, vx))
        beta_rev = _wrap(beta_fwd + math.pi)
        if abs(_wrap(beta_fwd - beta_prev)) <= abs(_wrap(beta_rev - beta_prev)):
            beta, v = beta_fwd, speed
        else:
            beta, v = beta_rev, -speed
        return KinematicParameters(beta=beta, kappa=omega / v, v=v, held=False)

    def parameters_from_wheels(
        self, angles, wheel_rates, previous: tuple | None = None
    ) -> KinematicParameters:
        """(β, κ, v) from measured steering angles and wheel rates (least squares).

        Composition of :meth:`body_twist_from_wheels` and
        :meth:`parameters_from_twist` (same v → 0 policy).
        """
        return self.parameters_from_twist(self.body_twist_from_wheels(angles, wheel_rates),
                                          previous)
