"""Joint-space tracking of q = (x, y, θ, η) (Section III.A, eq. 10-11, 59-61).

Kinematic stability condition (eq. 11): S(q, ϕ_ref)v_ref = q̇_des − Ω q̃.
Platform rows: σ(θ, ϕ_ref)v_ref = w with w = ξ̇_des − Ω_p ξ̃ (odom frame);
in the body frame w_b = R(θ)ᵀ(w_x, w_y), w_θ, and
:class:`~rover_wbc.controllers.kinematic_condition.KinematicParameterResolver`
solves it analytically (eq. 59-61: |v_ref| = ‖w_b,xy‖, β_ref = atan2, κ_ref =
w_θ/v_ref). Its derivative uses ẇ = ξ̈_des − Ω_p(ξ̇ − ξ̇_des) and
ẇ_b = R(θ)ᵀẇ_xy + θ̇·(w_b,y, −w_b,x) (analytic, no finite differences).
Arm rows: η̇_ref = η̇_des − Ω_m η̃, η̈_ref = η̈_des − Ω_m(η̇ − η̇_des).

Torque law (eq. 10): τ = M v̇_ref + C v_ref + g − τ_wgc − H s − SᵀK q̃, with
s = v − v_ref (eq. 12). Storage function (eq. 15) V = ½sᵀMs + ½q̃ᵀKq̃ and, in
free motion with the condition met exactly, V̇ = −sᵀHs − q̃ᵀKΩq̃ (eq. 17).

Note: eq. 59-61 apply Ω_p to errors in the rover frame; this class applies Ω_p
in the odom frame as eq. 11 is written. Both are the same for Ω_x = Ω_y (Exp. 1).

When the reference has stopped (``locked``), ϕ_ref is held and the platform
rows are met in the least-squares sense along the locked direction (the
nonholonomic platform cannot regulate a pose with a smooth law; Section III.C
regulation needs the arm's redundancy and is task-space only). The arm can be
held in Exp. 1 by a constant arm part of the joint reference: eq. 10-11 with
η_des constant is then a joint-space PD hold with gains Ω_m, K_m.
"""

from __future__ import annotations

import math

import numpy as np

from rover_wbc.controller_diagnostics import ControllerDiagnostics
from rover_wbc.controllers.base import WholeBodyLaw, pose_error
from rover_wbc.controllers.context import ControllerContext
from rover_wbc.robot_state import ControlMode, Phase, PlatformMode, RobotState

_TWO_PI = 2.0 * math.pi


def wrap_errors(err: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Wrap the entries of ``err`` selected by ``mask`` to (−π, π] (in place)."""
    sel = err[mask]
    err[mask] = sel - _TWO_PI * np.floor((sel + math.pi) / _TWO_PI)
    return err


class JointSpaceTracking(WholeBodyLaw):
    """Joint-space tracking controller (eq. 10-11, analytic platform solution eq. 59-61).

    ``step(state, reference, phase)`` takes a JointReference (q, q_dot,
    q_ddot (9,), stopped). In phases other than TRACKING the steering
    parameters are locked (see module docstring).
    """

    control_mode = ControlMode.JOINT

    def __init__(self, ctx: ControllerContext) -> None:
        """Attach to the shared context."""
        super().__init__(ctx)
        self._v = np.zeros(7)

    def step(self, state: RobotState, reference, phase: Phase):
        """See :meth:`WholeBodyLaw.step` (reference: a JointReference)."""
        ctx = self.ctx
        model = ctx.model
        ctx.update_model(state)
        q, qd = model.q, model.q_dot
        qt = wrap_errors(q - reference.q, ctx.wrap_mask)
        qtd = qd - reference.q_dot
        Om, K = ctx.j_omega, ctx.j_k
        w = reference.q_dot[:3] - Om[:3] * qt[:3]
        wd = reference.q_ddot[:3] - Om[:3] * qtd[:3]
        th = float(q[2])
        c, s = math.cos(th), math.sin(th)
        thd = float(qd[2])
        wx, wy = float(w[0]), float(w[1])
        wbx = c * wx + s * wy
        wby = -s * wx + c * wy
        wb = (wbx, wby, float(w[2]))
        wdx, wdy = float(wd[0]), float(wd[1])
        wbd = (c * wdx + s * wdy + thd * wby, -s * wdx + c * wdy - thd * wbx, float(wd[2]))
        if phase is Phase.TRACKING:
            pref = ctx.resolver.resolve(wb, wbd, ctx.dt)
        else:
            pref = ctx.resolver.project(wb, wbd, ctx.length)
        v_ref = np.empty(7)
        v_ref_dot = np.empty(7)
        v_ref[0] = pref.v
        v_ref[1:] = reference.q_dot[3:] - Om[3:] * qt[3:]
        v_ref_dot[0] = pref.v_dot
        v_ref_dot[1:] = reference.q_ddot[3:] - Om[3:] * qtd[3:]
        beta, kappa = pref.beta, pref.kappa
        v = ctx.measured_v(beta, kappa, self._v)
        sv = v - v_ref
        M = ctx.mass_matrix(beta, kappa)
        tau = ctx.feedforward(pref, v_ref, v_ref_dot)
        ca, sa = math.cos(th + beta), math.sin(th + beta)
        fK = np.empty(7)
        fK[0] = ca * K[0] * qt[0] + sa * K[1] * qt[1] + kappa * K[2] * qt[2]
        fK[1:] = K[3:] * qt[3:]
        k_v = np.empty(7)
        k_v[0] = ca * ca * K[0] + sa * sa * K[1] + kappa * kappa * K[2]
        k_v[1:] = K[3:]
        H = ctx.damping_matrix(lambda: ctx.damping.joint_space(M, k_v, ctx.j_zeta))
        wgc_in = ctx.wgc_input(v, pref.v, M, pref)
        tau_wgc = ctx.wgc.force(wgc_in)
        s_fb = sv
        if ctx.platform_mode is PlatformMode.VELOCITY:
            s_fb = sv.copy()
            s_fb[0] = 0.0
        tau[0] -= tau_wgc
        tau -= H @ s_fb
        tau -= fK
        out = ctx.finish(tau, pref, wgc_in)
        Ms = M @ sv
        V_kin = 0.5 * float(sv @ Ms)
        V_pot = 0.5 * float(qt @ (K * qt))
        V_dot = -float(sv @ (H @ sv)) - float(qt @ (K * Om * qt))
        T_ee = model.T_odom_ee
        T_des = ctx.forward_kinematics(reference.q)
        beta_m, kappa_m = ctx.measured_parameters()
        diag = ControllerDiagnostics._unchecked(
            stamp=state.stamp,
            phase=phase,
            platform_mode=ctx.platform_mode,
            control_mode=ControlMode.JOINT,
            x_tilde=pose_error(T_ee, T_des),
            q_tilde=qt,
            s=sv.copy(),
            tau=tau,
            V=V_kin + V_pot,
            V_kin=V_kin,
            V_pot=V_pot,
            V_ns=0.0,
            V_dot_model=V_dot,
            beta_ref=beta,
            kappa_ref=kappa,
            v_ref=pref.v,
            v_ref_dot=pref.v_dot,
            beta_ref_dot=pref.beta_dot,
            kappa_ref_dot=pref.kappa_dot,
            beta=beta_m,
            kappa=kappa_m,
            v=float(v[0]),
            tau_wgc=tau_wgc,
            saturated_torque=out.torque_saturated,
            saturated_v_ref=pref.saturated_v,
            saturated_kappa=pref.saturated_kappa,
            saturated_steering_rate=pref.saturated_rate or out.steering_rate_saturated,
            singular=pref.singular,
            T_odom_ee=T_ee,
            T_odom_ee_des=T_des,
        )
        return out.command, diag


__all__ = ['JointSpaceTracking', 'wrap_errors']
