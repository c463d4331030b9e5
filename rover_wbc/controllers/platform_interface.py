"""How the platform part of the whole-body reference reaches the wheel modules.

Both platform modes steer the wheels the same way: the steering angles
φ_i(ϕ_ref) of eq. 58 (with the wheel flip and hysteresis of
:class:`~rover_wbc.steering_kinematics.SteeringKinematics`) as position set
points, and the steering rates dφ_i/dt from (β̇_ref, κ̇_ref) as feed-forward,
bounded by the steering-rate limit. They differ in the drives:
:class:`~rover_wbc.controllers.platform_torque_mode.PlatformTorqueMode` turns the
generalized force τ_v into drive torques,
:class:`~rover_wbc.controllers.platform_velocity_mode.PlatformVelocityMode`
commands the wheel rates v_ref·ρ_i/r (eq. 27-35). Arm torques are saturated
per joint in both.
"""

from __future__ import annotations

import abc
import math
from typing import NamedTuple

import numpy as np

from rover_wbc.controller_config import Limits
from rover_wbc.controllers.kinematic_condition import PlatformReference
from rover_wbc.exceptions import InfeasibleError
from rover_wbc.robot_state import PlatformMode, WholeBodyCommand
from rover_wbc.steering_kinematics import SteeringKinematics


class PlatformOutput(NamedTuple):
    """A command and what its limits did.

    Attributes:
        command: The actuator command.
        torque_saturated: A drive or arm torque (or wheel rate) was clipped.
        steering_rate_saturated: A steering-rate feed-forward was clipped.
        tau_v_applied: Platform generalized force the drive torques produce, N
            (0 in velocity mode).
        alignment: The :func:`alignment_gate` factor the drive command was
            scaled by (1: steering aligned).
    """

    command: WholeBodyCommand
    torque_saturated: bool
    steering_rate_saturated: bool
    tau_v_applied: float
    alignment: float = 1.0


_BRANCHES = tuple((k * math.pi, k % 2 == 0) for k in (-2, -1, 0, 1, 2))
"""Candidate branches φ_raw + kπ of the steering angle: (kπ, whether k is even)."""


def _unchecked_command(angles, rates, mode, torques, wheel_rates, arm, saturated):
    """Build a WholeBodyCommand from fresh finite float arrays without re-validation."""
    for value in (angles, rates, torques, wheel_rates, arm):
        value.flags.writeable = False
    cmd = object.__new__(WholeBodyCommand)
    cmd.__dict__.update(  # frozen dataclass: bypass __setattr__ once
        steering_angles=angles, steering_rates=rates, platform_mode=mode,
        wheel_torques=torques, wheel_rates=wheel_rates, arm_torques=arm,
        saturated=bool(saturated),
    )
    return cmd


ALIGNED_ERROR = 0.10
"""Steering misalignment (rad, modulo π) up to which the drives get their full command."""
MISALIGNED_ERROR = 0.35
"""Steering misalignment (rad, modulo π) from which the drives get no command at all."""


def alignment_gate(commanded, measured) -> float:
    """Return the factor in [0, 1] that the drive command is scaled by (Assumption 2 check).

    The torque and velocity laws assume ideal steering (Assumption 2,
    φ ≡ φ(ϕ_ref)). While a wheel is far from its set point - above all while
    it turns by π to flip into its steering range, which takes π / rate limit
    seconds - the rolling constraints the laws rely on do not hold and drive
    torques or rates would push the platform sideways through misaligned
    wheels. The worst wheel's misalignment e (angle difference modulo π: a
    flipped wheel on the same line is aligned) gives the factor 1 for
    e <= ALIGNED_ERROR, 0 for e >= MISALIGNED_ERROR and linear in between.
    Without a measurement (None) the factor is 1.
    """
    if measured is None:
        return 1.0
    worst = 0.0
    for c, m in zip(commanded, measured):
        e = (c - m) % math.pi
        e = min(e, math.pi - e)
        if e > worst:
            worst = e
    if worst <= ALIGNED_ERROR:
        return 1.0
    if worst >= MISALIGNED_ERROR:
        return 0.0
    return (MISALIGNED_ERROR - worst) / (MISALIGNED_ERROR - ALIGNED_ERROR)


class SteeringMemory:
    """The last commanded and measured steering angles, shared by the platform interfaces.

    The wheel-flip hysteresis of eq. 58 starts from the commanded ones, so
    both platform modes must see the same ones (bumpless mode switches); the
    measured ones (set every cycle by the controller) feed :func:`alignment_gate`.
    """

    __slots__ = ('angles', 'valid', 'measured')

    def __init__(self) -> None:
        """Start without angles (the branch nearest 0 rad is taken first)."""
        self.angles = [0.0] * 4
        self.valid = False
        self.measured = None


class PlatformInterface(abc.ABC):
    """Family of platform command interfaces (torque or velocity drives)."""

    mode: PlatformMode

    def __init__(
        self, steering: SteeringKinematics, limits: Limits, memory: SteeringMemory | None = None
    ) -> None:
        """Take the steering kinematics, the limits (capped by the geometry's) and the memory."""
        geo = steering.geometry
        self.steering = steering
        self.limits = limits
        self._rate_max = min(limits.steering_rate_max, geo.steering_rate_limit)
        self._drive_max = min(limits.drive_torque_max, geo.drive_torque_limit)
        self._wheel_rate_max = min(limits.wheel_rate_max, geo.wheel_rate_limit)
        self._arm_max = np.asarray(limits.arm_torque_max, dtype=float)
        self._arm_max_list = tuple(self._arm_max.tolist()) if self._arm_max.ndim == 1 else ()
        self._lx = tuple(float(p[0]) for p in geo.wheel_positions)
        self._ly = tuple(float(p[1]) for p in geo.wheel_positions)
        self._lo, self._hi = geo.steering_range
        self._icr_tol = float(getattr(steering, '_icr_tol', 1e-6))
        self._radius = steering.wheel_radius
        self.memory = memory if memory is not None else SteeringMemory()

    def steer(self, ref: PlatformReference):
        """Steering angles, signed rolling factors and bounded rates of ϕ_ref (eq. 58).

        Same rule as :meth:`SteeringKinematics.steering_angles` and
        :meth:`~SteeringKinematics.steering_rates` (branch φ_raw + kπ inside the
        steering range nearest the previous angle, even k on ties; a wheel at the
        ICR holds its angle with rate 0), written with plain floats because it
        runs every cycle (the test suite checks both agree).

        Returns:
            (angles, rolling, rates, rate_clipped): three lists of 4 floats and
            whether a rate was clipped to the steering-rate bound.
        """
        beta, kappa, bd, kd = ref.beta, ref.kappa, ref.beta_dot, ref.kappa_dot
        cb, sb = math.cos(beta), math.sin(beta)
        lo, hi, tol, lim = self._lo, self._hi, self._icr_tol, self._rate_max
        lo_tol, hi_tol = lo - 1e-12, hi + 1e-12
        prev = self.memory.angles
        angles, rolling, rates = [0.0] * 4, [0.0] * 4, [0.0] * 4
        clipped = False
        for i in range(4):
            lx, ly = self._lx[i], self._ly[i]
            cx = cb - kappa * ly
            cy = sb + kappa * lx
            norm = math.hypot(cx, cy)
            ref_i = prev[i]
            if norm < tol:
                a = min(max(ref_i, lo), hi)
                angles[i] = a
                rolling[i] = math.cos(a) * cx + math.sin(a) * cy
                continue
            raw = math.atan2(cy, cx)
            best, best_dist, best_even = None, math.inf, True
            for offset, even in _BRANCHES:
                cand = raw + offset
                if cand < lo_tol or cand > hi_tol:
                    continue
                dist = abs(cand - ref_i)
                if dist < best_dist - 1e-12 or (even and abs(dist - best_dist) <= 1e-12):
                    best, best_dist, best_even = cand, dist, even
            if best is None:
                raise InfeasibleError(
                    f'steering wheel {i}: no branch of {raw:.6f} rad + k*pi inside [{lo}, {hi}]'
                )
            angles[i] = min(max(best, lo), hi)
            rolling[i] = norm if best_even else -norm
            n_dot = cb * bd + lx * kd
            d_dot = -sb * bd - ly * kd
            rate = (cx * n_dot - cy * d_dot) / (norm * norm)
            if rate > lim:
                rate, clipped = lim, True
            elif rate < -lim:
                rate, clipped = -lim, True
            rates[i] = rate
        self.memory.angles = angles
        self.memory.valid = True
        return angles, rolling, rates, clipped

    @property
    def previous_angles(self) -> np.ndarray | None:
        """The last commanded steering angles (4,), or None before the first command."""
        return np.array(self.memory.angles) if self.memory.valid else None

    @previous_angles.setter
    def previous_angles(self, angles) -> None:
        if angles is None:
            self.memory.angles = [0.0] * 4
            self.memory.valid = False
        else:
            self.memory.angles = [float(a) for a in angles]
            self.memory.valid = True

    def clip_arm(self, tau_arm: np.ndarray) -> tuple[np.ndarray, bool]:
        """Saturate the arm torques per joint; return them and whether any was clipped."""
        t = tau_arm.tolist() if type(tau_arm) is np.ndarray else None
        lim = self._arm_max_list
        if t is None or len(t) != len(lim) or not isinstance(t[0], float):
            out = np.clip(tau_arm, -self._arm_max, self._arm_max)
            return out, bool((out != tau_arm).any())
        # Same as np.clip (NaN stays NaN and counts as clipped), in plain floats.
        out = [(-h if x < -h else (h if x > h else x)) for x, h in zip(t, lim, strict=True)]
        return np.array(out), out != t or math.isnan(sum(t))

    @abc.abstractmethod
    def command(self, tau: np.ndarray, ref: PlatformReference) -> PlatformOutput:
        """Turn the generalized force τ (7,) and the platform reference into a command.

        Args:
            tau: Torque law output (7,): τ_v (N), then arm torques (Nm).
            ref: Platform reference of this cycle.
        """

    def hold(self, angles: np.ndarray, arm_torques: np.ndarray) -> WholeBodyCommand:
        """Return a stop command: steering at ``angles``, drives zero, arm torques clipped."""
        arm, sat = self.clip_arm(np.asarray(arm_torques, dtype=float))
        zeros = np.zeros(4)
        return _unchecked_command(
            np.array(angles, dtype=float), zeros, self.mode, zeros.copy(), zeros.copy(), arm, sat
        )


__all__ = ['PlatformInterface', 'PlatformOutput', 'SteeringMemory']
