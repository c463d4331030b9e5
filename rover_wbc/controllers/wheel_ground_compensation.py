"""Wheel-ground compensation τ_wgc (eq. 6-7): the generalized force on the platform coordinate v.

The torque laws (eq. 10, 37, 47) subtract τ_wgc = (τ_wgc,p, 0); only the
platform entry is nonzero (r = 2, so τ_wgc,p is a scalar along v). Assumption 3
of the paper says it can be computed; these models are three ways to do so:

* :class:`NoWheelGroundCompensation`: τ_wgc,p = 0 (the paper's experiments).
* :class:`RollingResistance`: a nominal rolling-resistance force
  τ_wgc,p = −c_rr·m·g·tanh(v_ref / v_smooth) (m the total robot mass). It is
  evaluated on v_ref, not the measured v: a smoothed sign of the measured
  speed would feed back with slope c_rr·m·g / v_smooth (thousands of Ns/m),
  i.e. act as negative damping.
* :class:`MomentumObserver`: a momentum-based disturbance observer on v
  (De Luca et al.). With p = (M v)₀ and, from Ṁ = C + Cᵀ (skew symmetry),
  ṗ = (Cᵀv)₀ − g₀ + τ₀ + τ_ext,₀, the residual
  r = K_o·(p(t) − p(t₀) − ∫(τ₀ + (Cᵀv)₀ − g₀ + r) dt) obeys ṙ = K_o(τ_ext,₀ − r):
  a first-order estimate of everything acting along v that the model lacks
  (wheel-ground forces, and contacts too). It is bounded by ``observer_limit``
  so large pushes are only partly compensated, and active in platform torque
  mode only (in velocity mode the drives reject the disturbance themselves).
"""

from __future__ import annotations

import abc
import math
from typing import NamedTuple

from rover_wbc.controller_config import WheelGroundConfig

G0 = 9.80665
"""Standard gravity, m/s²."""


class WgcInput(NamedTuple):
    """What a τ_wgc model may use in one cycle.

    Attributes:
        dt: Time since the previous cycle, s.
        v: Measured platform speed v, m/s.
        v_ref: Reference speed v_ref, m/s.
        momentum: Generalized momentum along v, (M v)₀, N s.
        coriolis: (Cᵀ v)₀, N.
        gravity: g₀, N.
        torque_mode: True when the drives take torques this cycle.
    """

    dt: float
    v: float
    v_ref: float
    momentum: float
    coriolis: float
    gravity: float
    torque_mode: bool


class WheelGroundCompensation(abc.ABC):
    """Family of τ_wgc,p models (platform generalized force along v, N)."""

    needs_momentum = False
    """True if :meth:`force` reads ``momentum``, ``coriolis`` and ``gravity``."""

    def reset(self) -> None:  # noqa: B027 - optional hook, stateless models keep it
        """Forget any internal state (called on reset, stop and mode switches)."""

    @abc.abstractmethod
    def force(self, inp: WgcInput) -> float:
        """Return τ_wgc,p for this cycle, N (the law subtracts it)."""

    def record(self, inp: WgcInput, tau_v_applied: float) -> None:  # noqa: B027 - optional
        """Tell the model which platform force was applied this cycle, N."""


class NoWheelGroundCompensation(WheelGroundCompensation):
    """τ_wgc,p = 0."""

    def force(self, inp: WgcInput) -> float:
        """Return 0."""
        return 0.0


class RollingResistance(WheelGroundCompensation):
    """Nominal rolling resistance −c_rr·m·g·tanh(v_ref / v_smooth)."""

    def __init__(self, config: WheelGroundConfig, mass: float) -> None:
        """Use ``config.c_rr``, ``config.v_smooth`` and the robot ``mass`` (kg)."""
        self._f = config.c_rr * mass * G0
        self._vs = config.v_smooth

    def force(self, inp: WgcInput) -> float:
        """Return −c_rr·m·g·tanh(v_ref / v_smooth), N."""
        return -self._f * math.tanh(inp.v_ref / self._vs)


class MomentumObserver(WheelGroundCompensation):
    """Momentum-based disturbance observer on v (see module docstring).

    Args:
        gain: Observer gain K_o, 1/s (the estimate's bandwidth).
        limit: Bound on |estimate|, N.
    """

    needs_momentum = True

    def __init__(self, gain: float, limit: float) -> None:
        """Store the gain and limit; start with a zero estimate."""
        self.gain = float(gain)
        self.limit = float(limit)
        self.reset()

    def reset(self) -> None:
        """Zero the estimate and restart the integral at the next cycle."""
        self._p0 = None
        self._integral = 0.0
        self._r = 0.0
        self._prev = None

    @property
    def estimate(self) -> float:
        """The current estimate of τ_ext along v, N."""
        return self._r

    def force(self, inp: WgcInput) -> float:
        """Update the residual with the current momentum and return it (torque mode)."""
        if not inp.torque_mode:
            self.reset()
            return 0.0
        if self._p0 is None:
            self._p0 = inp.momentum
        elif self._prev is not None:
            tau_prev, cor_prev, g_prev = self._prev
            self._integral += (tau_prev + cor_prev - g_prev + self._r) * inp.dt
            r = self.gain * (inp.momentum - self._p0 - self._integral)
            self._r = min(max(r, -self.limit), self.limit)
        return self._r

    def record(self, inp: WgcInput, tau_v_applied: float) -> None:
        """Store this cycle's applied force and model terms for the next integration step."""
        if inp.torque_mode:
            self._prev = (tau_v_applied, inp.coriolis, inp.gravity)


def make_wheel_ground_compensation(config: WheelGroundConfig, mass: float):
    """Return the τ_wgc model named by ``config.model``."""
    if config.model == 'rolling_resistance':
        return RollingResistance(config, mass)
    if config.model == 'observer':
        return MomentumObserver(config.observer_gain, config.observer_limit)
    return NoWheelGroundCompensation()


__all__ = [
    'G0',
    'MomentumObserver',
    'NoWheelGroundCompensation',
    'RollingResistance',
    'WgcInput',
    'WheelGroundCompensation',
    'make_wheel_ground_compensation',
]
