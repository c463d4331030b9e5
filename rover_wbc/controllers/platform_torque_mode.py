"""Platform torque mode: τ_v of the whole-body torque law becomes drive torques (eq. 10/37/47)."""

from __future__ import annotations

import numpy as np

from rover_wbc.controllers.kinematic_condition import PlatformReference
from rover_wbc.controllers.platform_interface import (
    PlatformInterface,
    PlatformOutput,
    _unchecked_command,
    alignment_gate,
)
from rover_wbc.exceptions import InfeasibleError
from rover_wbc.robot_state import PlatformMode


class PlatformTorqueMode(PlatformInterface):
    """Drive torques by the least-norm split of τ_v; steering to φ(ϕ_ref) with rate feed-forward.

    The split τ_w,i = r ρ_i τ_v / Σρ_j² (power balance τ_v = Σ τ_w,i ρ_i / r,
    as :meth:`SteeringKinematics.drive_torques`); when a torque exceeds the
    drive limit all four are scaled by one factor, so the force keeps its
    direction. While the steering is far from its set point (a wheel flip in
    progress) the torques are scaled down by :func:`alignment_gate`. The
    wheel rates of the command are those v_ref implies (for information; the
    drives do not use them in this mode).
    """

    mode = PlatformMode.TORQUE

    def command(self, tau: np.ndarray, ref: PlatformReference) -> PlatformOutput:
        """See :meth:`PlatformInterface.command`."""
        angles, rho, rates, rate_sat = self.steer(ref)
        r = self._radius
        denom = rho[0] * rho[0] + rho[1] * rho[1] + rho[2] * rho[2] + rho[3] * rho[3]
        if denom < 1e-12:
            raise InfeasibleError('drive torques: all rolling factors vanish; no wheel can drive')
        # Assumption 2 check: no drive torque through misaligned wheels.
        gate = alignment_gate(angles, self.memory.measured)
        gain = gate * r * float(tau[0]) / denom
        torques = [gain * rho[0], gain * rho[1], gain * rho[2], gain * rho[3]]
        peak = max(abs(torques[0]), abs(torques[1]), abs(torques[2]), abs(torques[3]))
        sat = peak > self._drive_max
        if sat:
            scale = self._drive_max / peak
            torques = [scale * x for x in torques]
        tau_v = (torques[0] * rho[0] + torques[1] * rho[1] + torques[2] * rho[2]
                 + torques[3] * rho[3]) / r
        wlim = self._wheel_rate_max
        k = ref.v / r
        wheel_rates = [(-wlim if y < -wlim else (wlim if y > wlim else y))
                       for y in (k * rho[0], k * rho[1], k * rho[2], k * rho[3])]
        arm, arm_sat = self.clip_arm(tau[1:])
        sat = sat or arm_sat
        cmd = _unchecked_command(
            np.array(angles), np.array(rates), self.mode, np.array(torques),
            np.array(wheel_rates), arm,
            sat or rate_sat or ref.saturated_v or ref.saturated_kappa or ref.saturated_rate,
        )
        return PlatformOutput(cmd, sat, rate_sat, tau_v, gate)


__all__ = ['PlatformTorqueMode']
