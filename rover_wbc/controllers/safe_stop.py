"""Safe stop: drives to zero, steering holding, arm gravity-compensated and damped."""

from __future__ import annotations

import math

import numpy as np

from rover_wbc.controller_diagnostics import ControllerDiagnostics
from rover_wbc.controllers.base import WholeBodyLaw
from rover_wbc.robot_state import ControlMode, Phase, RobotState, WholeBodyCommand

SAFE_ARM_DAMPING = np.array([2.0, 2.0, 2.0, 0.5, 0.5, 0.5])
"""Arm joint damping of the safe stop, Nms/rad (η̇ = 0.5 rad/s costs at most 1 Nm)."""


class SafeStop(WholeBodyLaw):
    """The safe-stop law.

    Drive torques and wheel rates are zero, the steering holds its last
    commanded angles (the measured ones if there are none), and the arm gets
    τ = g_m(q) − D η̇ (gravity compensation with joint damping, saturated).
    If the model cannot be evaluated (or yields non-finite values) the arm
    torques are zero instead. The command is always finite.
    """

    control_mode = ControlMode.TASK

    def step(self, state: RobotState, reference, phase: Phase = Phase.STOPPED):
        """Return the safe-stop command and diagnostics (``reference`` is ignored)."""
        ctx = self.ctx
        angles = ctx.previous_angles
        if angles is None:
            angles = np.array(state.steering_angles)
        arm = np.zeros(6)
        T_ee = np.eye(4)
        try:
            ctx.model.update(state.q, state.q_dot)
            cand = ctx.model.g_nu[3:] - SAFE_ARM_DAMPING * state.q_dot[3:]
            if math.isfinite(float(cand.sum())):
                arm = cand
                T_ee = ctx.model.T_odom_ee
        except (ArithmeticError, ValueError):
            pass
        cmd = ctx.interface.hold(angles, arm)
        return cmd, stop_diagnostics(state, ctx, T_ee, self.fault)

    fault = ''
    """Why the controller stopped (reported in the diagnostics)."""


def stop_diagnostics(
    state: RobotState, ctx, T_ee: np.ndarray, fault: str
) -> ControllerDiagnostics:
    """Diagnostics of a stopped cycle: zero references, the measured pose."""
    z6, z9, z7 = np.zeros(6), np.zeros(9), np.zeros(7)
    return ControllerDiagnostics._unchecked(
        stamp=state.stamp, phase=Phase.STOPPED, platform_mode=ctx.platform_mode,
        control_mode=ctx.config.control_mode, x_tilde=z6, q_tilde=z9, s=z7, tau=z7.copy(),
        V=0.0, V_kin=0.0, V_pot=0.0, V_ns=0.0, V_dot_model=0.0,
        beta_ref=ctx.resolver.beta, kappa_ref=ctx.resolver.kappa, v_ref=0.0, v_ref_dot=0.0,
        beta_ref_dot=0.0, kappa_ref_dot=0.0, beta=ctx.beta_meas, kappa=ctx.kappa_meas, v=0.0,
        tau_wgc=0.0, saturated_torque=False, saturated_v_ref=False, saturated_kappa=False,
        saturated_steering_rate=False, singular=False, T_odom_ee=T_ee,
        T_odom_ee_des=T_ee.copy(), fault=fault,
    )


def safe_stop_command(state: RobotState, ctx) -> WholeBodyCommand:
    """Return the minimal stop command (zero arm torques) used when even the model fails."""
    angles = ctx.previous_angles
    if angles is None or not np.isfinite(angles).all():
        angles = state.steering_angles
    return WholeBodyCommand.safe_stop(angles, ctx.platform_mode)


__all__ = ['SAFE_ARM_DAMPING', 'SafeStop', 'safe_stop_command', 'stop_diagnostics']
