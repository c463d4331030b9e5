"""Platform velocity mode (Section III.A.3, eq. 27-35): the drives follow v_ref.

The kinematic stability condition still yields (ϕ_ref, v_ref); the wheel
drives' own velocity loops realise v_ref (Assumption 4: v ≃ v_ref), so no
platform torque is computed. The arm torque is the arm rows of the torque law
with the platform velocity error taken as zero (eq. 33): it keeps the
compensation of the platform-arm inertia coupling M_pmᵀ v̇_ref and C_mp v_ref
and damps only the arm velocity error (H_m σ).
"""

from __future__ import annotations

import numpy as np

from rover_wbc.controllers.kinematic_condition import PlatformReference
from rover_wbc.controllers.platform_interface import (
    PlatformInterface,
    PlatformOutput,
    _unchecked_command,
    alignment_gate,
)
from rover_wbc.robot_state import PlatformMode


class PlatformVelocityMode(PlatformInterface):
    """Wheel rates v_ref·ρ_i/r from the steering solution; arm torques by eq. 33.

    If a wheel rate exceeds the limit all four are scaled by one factor, so
    the platform still moves along the commanded path (only slower); while
    the steering is far from its set point (a wheel flip in progress) the
    rates are scaled down by :func:`alignment_gate`.
    """

    mode = PlatformMode.VELOCITY

    def command(self, tau: np.ndarray, ref: PlatformReference) -> PlatformOutput:
        """See :meth:`PlatformInterface.command`; ``tau[0]`` is ignored."""
        angles, rho, rates, rate_sat = self.steer(ref)
        # Assumption 2 check: no wheel rates through misaligned wheels.
        gate = alignment_gate(angles, self.memory.measured)
        k = gate * ref.v / self._radius
        wheel_rates = [k * x for x in rho]
        peak = max(abs(wheel_rates[0]), abs(wheel_rates[1]), abs(wheel_rates[2]),
                   abs(wheel_rates[3]))
        sat = peak > self._wheel_rate_max
        if sat:
            scale = self._wheel_rate_max / peak
            wheel_rates = [scale * x for x in wheel_rates]
        arm, arm_sat = self.clip_arm(tau[1:])
        sat = sat or arm_sat
        cmd = _unchecked_command(
            np.array(angles), np.array(rates), self.mode, np.zeros(4), np.array(wheel_rates),
            arm, sat or rate_sat or ref.saturated_v or ref.saturated_kappa or ref.saturated_rate,
        )
        return PlatformOutput(cmd, sat, rate_sat, 0.0, gate)


__all__ = ['PlatformVelocityMode']
