"""Platform part of the kinematic stability conditions: from a wanted body twist to (v, β, κ).

Every kinematic condition of the paper (eq. 11, 40, 52) asks, for the
platform, for a body twist w = (w_x, w_y, w_θ) (``base_link`` axes) that the
rover must realise as S_b(ϕ_ref)·v_ref = (cos β, sin β, κ)·v (eq. 57).
Solved exactly (eq. 59-61 in the body frame):

    |v_ref| = ‖(w_x, w_y)‖,  β_ref = atan2(w_y, w_x) (+π when v_ref < 0),
    κ_ref = w_θ / v_ref,

with the time derivatives from ẇ (the caller differentiates its condition
analytically): with e = (cos β, sin β), e⊥ = (−sin β, cos β),

    v̇ = eᵀẇ_xy + β̇·e⊥ᵀw_xy,  β̇ = e⊥ᵀẇ_xy / v,  κ̇ = (ẇ_θ − κ v̇) / v.

:class:`KinematicParameterResolver` adds the choices the paper leaves open:

* Sign of v_ref: of (β, v) and (β + π, −v) the one whose β is nearest the
  previous β_ref is taken (drive backwards rather than turn the wheels by π),
  with a hysteresis band so the sign does not chatter when w is nearly
  perpendicular to the current direction.
* v → 0 (‖w_xy‖ < v_eps, Assumption 1 fails): β_ref is held, v_ref is the
  projection of w_xy on the held direction (→ 0 smoothly), and κ_ref uses the
  regularised inverse κ = w_θ v / v_eps² below |v| = v_eps (continuous at
  v_eps, → 0 with v). No NaN, no steering flip-flop.
* Limits: β̇ and κ̇ are rate limited (steering-rate bound), |κ| ≤ κ_max,
  |v| ≤ v_ref_max (κ is computed before the speed is clipped, so the path
  curvature is kept and only the speed drops). Whenever β is rate limited,
  v_ref is the projection of w_xy on the commanded direction, so the platform
  only moves along the way its wheels point.
* β is wrapped to (−π, π]; all differences use the wrapped difference.

The derivatives returned are the exact derivatives of the produced signals
(the rate of a rate-limited signal is its rate limit, a clipped signal has
zero rate), so v̇_ref and ϕ̇_ref stay consistent with v_ref and ϕ_ref.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from rover_wbc.controller_config import Limits

_TWO_PI = 2.0 * math.pi
_SIGN_HYSTERESIS = 0.2
"""rad: the reversed driving sign must be this much nearer before it is taken."""


def wrap_angle(a: float) -> float:
    """Wrap an angle to (−π, π]."""
    a = math.fmod(a + math.pi, _TWO_PI)
    if a <= 0.0:
        a += _TWO_PI
    return a - math.pi


class PlatformReference(NamedTuple):
    """Reference values for the platform (one cycle).

    Attributes:
        v: v_ref, m/s (signed).
        beta: β_ref, rad, in (−π, π].
        kappa: κ_ref, 1/m.
        v_dot: v̇_ref, m/s².
        beta_dot: β̇_ref, rad/s.
        kappa_dot: κ̇_ref, 1/(m s).
        saturated_v: |v_ref| was clipped.
        saturated_kappa: |κ_ref| was clipped.
        saturated_rate: β̇ or κ̇ was rate limited.
        singular: The v → 0 policy held the direction.
    """

    v: float
    beta: float
    kappa: float
    v_dot: float
    beta_dot: float
    kappa_dot: float
    saturated_v: bool = False
    saturated_kappa: bool = False
    saturated_rate: bool = False
    singular: bool = False

    @property
    def exact(self) -> bool:
        """True when no limit or policy modified the exact solution."""
        return not (self.saturated_v or self.saturated_kappa or self.saturated_rate
                    or self.singular)


class KinematicParameterResolver:
    """Turns a wanted body twist into (v_ref, β_ref, κ_ref) and their rates (see module doc).

    Holds the previous β_ref, κ_ref and the driving sign between cycles.
    """

    def __init__(self, limits: Limits, beta: float = 0.0, kappa: float = 0.0) -> None:
        """Start with the given kinematic parameters (e.g. the measured ones)."""
        self.limits = limits
        self.reset(beta, kappa)

    def reset(self, beta: float, kappa: float, v: float = 0.0) -> None:
        """Set the previous values (β, κ in range, v's sign as the driving sign)."""
        k = self.limits.kappa_max
        self._beta = wrap_angle(float(beta))
        self._kappa = min(max(float(kappa), -k), k)
        self._sign = -1.0 if v < 0.0 else 1.0

    @property
    def beta(self) -> float:
        """The last β_ref, rad."""
        return self._beta

    @property
    def kappa(self) -> float:
        """The last κ_ref, 1/m."""
        return self._kappa

    def resolve(self, w, w_dot, dt: float) -> PlatformReference:
        """Solve S_b(ϕ)v = w for (v, β, κ) with the policy of the module docstring.

        Args:
            w: Wanted body twist (w_x, w_y, w_θ) in base_link, m/s, m/s, rad/s.
            w_dot: Its time derivative.
            dt: Time since the previous call, s (for the rate limiters).

        Returns:
            The platform reference; also stored as the new previous values.
        """
        lim = self.limits
        wx, wy, wt = float(w[0]), float(w[1]), float(w[2])
        wxd, wyd, wtd = float(w_dot[0]), float(w_dot[1]), float(w_dot[2])
        beta_prev = self._beta
        n = math.hypot(wx, wy)
        singular = n < lim.v_eps
        rate_sat = False
        if singular:
            beta = beta_prev
            beta_dot = 0.0
        else:
            b_fwd = math.atan2(wy, wx)
            d_fwd = wrap_angle(b_fwd - beta_prev)
            d_rev = wrap_angle(b_fwd + math.pi - beta_prev)
            # Prefer the current driving sign unless the other is clearly nearer.
            if self._sign > 0.0:
                use_fwd = abs(d_fwd) <= abs(d_rev) + _SIGN_HYSTERESIS
            else:
                use_fwd = abs(d_fwd) + _SIGN_HYSTERESIS < abs(d_rev)
            d = d_fwd if use_fwd else d_rev
            v_signed = n if use_fwd else -n
            step = lim.beta_rate_max * dt
            if abs(d) > step:
                beta = wrap_angle(beta_prev + math.copysign(step, d))
                beta_dot = math.copysign(lim.beta_rate_max, d)
                rate_sat = True
            else:
                beta = wrap_angle(beta_prev + d)
                cb, sb = math.cos(beta), math.sin(beta)
                beta_dot = (-sb * wxd + cb * wyd) / v_signed
        cb, sb = math.cos(beta), math.sin(beta)
        v = cb * wx + sb * wy
        v_dot = cb * wxd + sb * wyd + beta_dot * (-sb * wx + cb * wy)
        eps = lim.v_eps
        if abs(v) >= eps:
            kappa = wt / v
            kappa_dot = (wtd - kappa * v_dot) / v
        else:
            kappa = wt * v / (eps * eps)
            kappa_dot = (wtd * v + wt * v_dot) / (eps * eps)
        kappa_sat = False
        if abs(kappa) > lim.kappa_max:
            kappa = math.copysign(lim.kappa_max, kappa)
            kappa_dot = 0.0
            kappa_sat = True
        dk = kappa - self._kappa
        kstep = lim.kappa_rate_max * dt
        if abs(dk) > kstep:
            kappa = self._kappa + math.copysign(kstep, dk)
            kappa_dot = math.copysign(lim.kappa_rate_max, dk)
            rate_sat = True
        v_sat = False
        if abs(v) > lim.v_ref_max:
            v = math.copysign(lim.v_ref_max, v)
            v_dot = 0.0
            v_sat = True
        self._beta = beta
        self._kappa = kappa
        if abs(v) >= eps:
            self._sign = 1.0 if v > 0.0 else -1.0
        return PlatformReference(v, beta, kappa, v_dot, beta_dot, kappa_dot,
                                 v_sat, kappa_sat, rate_sat, singular)

    def project(self, w, w_dot, length: float) -> PlatformReference:
        """Locked ϕ (regulation): least-squares v with S_b(ϕ̄)v ≈ w, ϕ̇ = 0.

        v = σ_bᵀ W w / σ_bᵀ W σ_b with W = diag(1, 1, length²) (length converts
        the yaw rate to a speed), and v̇ likewise from ẇ. Clipped to v_ref_max.

        Args:
            w: Wanted body twist (3,).
            w_dot: Its time derivative (3,).
            length: Characteristic platform length, m.
        """
        beta, kappa = self._beta, self._kappa
        cb, sb = math.cos(beta), math.sin(beta)
        l2 = length * length
        den = 1.0 + l2 * kappa * kappa
        v = (cb * float(w[0]) + sb * float(w[1]) + l2 * kappa * float(w[2])) / den
        v_dot = (cb * float(w_dot[0]) + sb * float(w_dot[1]) + l2 * kappa * float(w_dot[2])) / den
        v_sat = False
        if abs(v) > self.limits.v_ref_max:
            v = math.copysign(self.limits.v_ref_max, v)
            v_dot = 0.0
            v_sat = True
        return PlatformReference(v, beta, kappa, v_dot, 0.0, 0.0, v_sat, False, False, False)


__all__ = ['KinematicParameterResolver', 'PlatformReference', 'wrap_angle']
