"""Task-space tracking with redundancy resolution by coordinate splitting (eq. 37-54).

Task: the end-effector pose in odom, x̃ = (p − p_des, log(R·R_desᵀ))
(:mod:`~rover_wbc.controllers.orientation_error`). Null space: the arm joints
q_y (default 4, 5, 6), the remaining coordinates q_x = (x, y, θ, η1, η2, η3).

Kinematic condition (eq. 52-53), written in u = (w_b, η̇) ∈ R⁹ where w_b is the
platform's body twist (w_b = σ_b v with σ_b = (cos β, sin β, κ)) and J_ν the
Jacobian w.r.t. pinocchio's ν = (body twist, η̇), so that J S v = J_ν u:

    rows 1-3:  J_ν,lin u = ṗ_des − Ω_trans p̃
    rows 4-6:  J_ν,rot u = R_e ω_des − J_l(e) Ω_rot e        (SO(3), see below)
    rows 7-9:  η̇_y = q̇_y,des − L q̃_y                          (eq. 53)

The last three rows fix η̇_y, so the 6x6 system J_ν[:, x] u_x = b − J_ν[:, y] η̇_y
is solved (LU, LAPACK). The platform part w_b becomes (v_ref, β_ref, κ_ref)
through :class:`~rover_wbc.controllers.kinematic_condition.KinematicParameterResolver`.

Analytic derivative (no finite differences): A = J_ν[:, x] changes as
Ȧ = J̇_ν[:, x] (pinocchio's frame Jacobian time variation along the measured
motion), so A u̇_x = ḃ − J̇_ν u − J_ν[:, y] η̈_y with the same LU, where
ḃ_lin = p̈_des − Ω_trans(ṗ − ṗ_des), ḃ_rot = ω × (R_e ω_des) + R_e ω̇_des −
J̇_l(e, ė)Ω_rot e − J_l(e)Ω_rot ė, ė = J_l(e)⁻¹(ω − R_e ω_des), and
η̈_y = q̈_y,des − L(q̇_y − q̇_y,des). ẇ_b then gives v̇_ref, β̇_ref, κ̇_ref.

Orientation rows: writing them with J_l(e) makes ė = −Ω_rot e exactly when
s = 0, and the stiffness term below uses J_l(e)⁻ᵀ, so eq. 43/54 hold exactly
(not only for small errors).

Torque law (eq. 47-48): τ = M v̇_ref + C v_ref + g − τ_wgc − H s
− Sᵀ J_aᵀ K_x x̃ − τ_y with J_aᵀK_x x̃ = J_νᵀ (K_trans p̃, J_l(e)⁻ᵀ K_rot e) in
body form and τ_y = G q̃_y on the null-space rows. Storage function (eq. 49)
V = ½sᵀMs + ½x̃ᵀK_x x̃ + ½q̃_yᵀGq̃_y; eq. 54: V̇ = −sᵀHs − x̃ᵀK_xΩ_x x̃ − q̃_yᵀGLq̃_y.

Singular split (rank-deficient 6x6 block, e.g. an upright arm mount with joint 1
not in q_y): task-priority least squares, flagged ``singular``
(:mod:`~rover_wbc.controllers.coordinate_splitting`).
"""

from __future__ import annotations

import math

import numpy as np

from rover_wbc.controller_diagnostics import ControllerDiagnostics
from rover_wbc.controllers import orientation_error as so3
from rover_wbc.controllers.base import WholeBodyLaw
from rover_wbc.controllers.context import ControllerContext
from rover_wbc.controllers.coordinate_splitting import solve_split
from rover_wbc.controllers.kinematic_condition import PlatformReference
from rover_wbc.robot_state import ControlMode, Phase, PlatformMode, RobotState


def _wrap_vec(x: np.ndarray) -> np.ndarray:
    return x - 2.0 * math.pi * np.floor((x + math.pi) / (2.0 * math.pi))


class TaskErrors:
    """Task errors and the right-hand sides of the kinematic condition for one cycle.

    Attributes:
        x_tilde: (p̃, e) (6,).
        b: ẋ_des − Ω_x x̃ in the form of the module docstring (6,).
        b_dot: Its time derivative (6,).
        x_dot: Measured end-effector twist J_ν ν (6,).
        e: Rotation error as a 3-tuple.
    """

    __slots__ = ('x_tilde', 'b', 'b_dot', 'x_dot', 'e', 'coeffs')

    def __init__(self, ctx: ControllerContext, reference, static: bool = False) -> None:
        """Compute the errors of the model's last update against ``reference``.

        Args:
            ctx: Controller context (model updated this cycle, Ω_x).
            reference: TaskReference (pose, twist, acceleration in odom).
            static: Ignore the reference's twist and acceleration (ẋ_des ≡ 0,
                regulation).
        """
        model = ctx.model
        x_dot = model.J_nu @ model.nu
        T_des = reference.T_odom_ee
        R_e = model.R_odom_ee @ T_des[:3, :3].T
        e = so3.rotation_vector(R_e)
        p = model.p_odom_ee.tolist()
        pd = T_des[:3, 3].tolist()
        xd = x_dot.tolist()
        o0, o1, o2, o3, o4, o5 = ctx.omega_x_list
        pt = (p[0] - pd[0], p[1] - pd[1], p[2] - pd[2])
        omega = xd[3:]
        Oe = (o3 * e[0], o4 * e[1], o5 * e[2])
        co = so3.jacobian_coefficients(e)
        JOe = so3.left_jacobian_times(e, Oe, co)
        if static:
            tw = (0.0, 0.0, 0.0)
            acc = (0.0, 0.0, 0.0)
            w_d = (0.0, 0.0, 0.0)
            rel = omega
            extra = (0.0, 0.0, 0.0)
        else:
            twist = reference.twist_odom.tolist()
            accel = reference.accel_odom.tolist()
            tw, acc = twist[:3], accel[:3]
            w_d = (R_e @ reference.twist_odom[3:]).tolist()
            alpha_d = (R_e @ reference.accel_odom[3:]).tolist()
            rel = (omega[0] - w_d[0], omega[1] - w_d[1], omega[2] - w_d[2])
            wxw = so3.cross(omega, w_d)
            extra = (wxw[0] + alpha_d[0], wxw[1] + alpha_d[1], wxw[2] + alpha_d[2])
        e_dot = so3.left_jacobian_inverse_times(e, rel, co)
        Oed = (o3 * e_dot[0], o4 * e_dot[1], o5 * e_dot[2])
        dJOe = so3.left_jacobian_dot_times(e, e_dot, Oe, co)
        JOed = so3.left_jacobian_times(e, Oed, co)
        self.b = np.array((
            tw[0] - o0 * pt[0], tw[1] - o1 * pt[1], tw[2] - o2 * pt[2],
            w_d[0] - JOe[0], w_d[1] - JOe[1], w_d[2] - JOe[2],
        ))
        self.b_dot = np.array((
            acc[0] - o0 * (xd[0] - tw[0]), acc[1] - o1 * (xd[1] - tw[1]),
            acc[2] - o2 * (xd[2] - tw[2]),
            extra[0] - dJOe[0] - JOed[0], extra[1] - dJOe[1] - JOed[1],
            extra[2] - dJOe[2] - JOed[2],
        ))
        self.x_tilde = np.array(pt + e)
        self.x_dot = x_dot
        self.e = e
        self.coeffs = co


def task_wrench(ctx: ControllerContext, err: TaskErrors) -> np.ndarray:
    """F = (K_trans p̃, J_l(e)⁻ᵀ K_rot e) (6,), so that J_aᵀK_x x̃ = J_νᵀ f."""
    k = ctx.k_x
    x = err.x_tilde
    e = err.e
    f = np.empty(6)
    f[:3] = k[:3] * x[:3]
    f[3:] = so3.left_jacobian_inverse_transpose_times(
        e, (float(k[3]) * e[0], float(k[4]) * e[1], float(k[5]) * e[2]), err.coeffs
    )
    return f


class _TaskSpaceLaw(WholeBodyLaw):
    """Shared parts of the task-space laws (tracking and regulation)."""

    control_mode = ControlMode.TASK

    def __init__(self, ctx: ControllerContext) -> None:
        """Attach to the shared context."""
        super().__init__(ctx)
        self._v = np.zeros(7)

    def _finish(
        self,
        state: RobotState,
        reference,
        phase: Phase,
        err: TaskErrors,
        pref: PlatformReference,
        v_ref: np.ndarray,
        v_ref_dot: np.ndarray,
        ns_v: tuple,
        qy_t: np.ndarray,
        l_ns: np.ndarray,
        g_ns: np.ndarray,
        singular: bool,
        kinematic: bool = True,
    ):
        """Torque law (eq. 47), command and diagnostics, common to tracking and regulation.

        ``kinematic`` says whether v_ref came from the kinematic condition (then
        V_dot_model is eq. 54) or is zero (impedance: V̇ = −sᵀHs).
        """
        ctx = self.ctx
        model = ctx.model
        beta, kappa = pref.beta, pref.kappa
        v = ctx.measured_v(beta, kappa, self._v)
        sv = v - v_ref
        M = ctx.mass_matrix(beta, kappa)
        J = model.J_nu
        Jt = ctx.task_jacobian(J, beta, kappa)
        f = task_wrench(ctx, err)
        fK = Jt.T @ f
        ns_idx = list(ns_v)
        gq = g_ns * qy_t
        fK[ns_idx] += gq
        H = ctx.damping_matrix(
            lambda: ctx.damping.task_space(
                M, Jt, ctx.k_x, ctx.zeta_x, ns_v, g_ns, ctx.zeta_ns
            )
        )
        tau = ctx.feedforward(pref, v_ref, v_ref_dot)
        wgc_in = ctx.wgc_input(v, pref.v, M, pref)
        tau_wgc = ctx.wgc.force(wgc_in)
        Hs = H @ sv
        tau -= fK
        tau[0] -= tau_wgc
        if ctx.platform_mode is PlatformMode.VELOCITY:  # eq. 33: s_v taken as 0
            tau -= Hs - H[:, 0] * float(sv[0])
        else:
            tau -= Hs
        out = ctx.finish(tau, pref, wgc_in)
        x = err.x_tilde
        kx = ctx.k_x * x
        V_kin = 0.5 * float(sv @ (M @ sv))
        V_pot = 0.5 * float(x @ kx)
        V_ns = 0.5 * float(qy_t @ gq)
        V_dot = -float(sv @ Hs)
        if kinematic:  # eq. 54; with v_ref = 0 (impedance) only the damping term remains
            V_dot -= float(kx @ (ctx.omega_x * x)) + float(gq @ (l_ns * qy_t))
        q_tilde = np.zeros(9)
        q_tilde[[2 + j for j in ns_idx]] = qy_t
        beta_m, kappa_m = ctx.measured_parameters()
        diag = ControllerDiagnostics._unchecked(
            stamp=state.stamp,
            phase=phase,
            platform_mode=ctx.platform_mode,
            control_mode=ControlMode.TASK,
            x_tilde=x,
            q_tilde=q_tilde,
            s=sv,
            tau=tau,
            V=V_kin + V_pot + V_ns,
            V_kin=V_kin,
            V_pot=V_pot,
            V_ns=V_ns,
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
            singular=singular or pref.singular,
            T_odom_ee=model.T_odom_ee,
            T_odom_ee_des=np.array(reference.T_odom_ee),
        )
        return out.command, diag

    def _null_space_reference(self, reference, joints: tuple):
        """(q_y,des, q̇_y,des, q̈_y,des) for ``joints`` from the reference or the held target."""
        ctx = self.ctx
        k = len(joints)
        if reference.q_y is not None:
            idx = [ctx.ns_joints.index(j) for j in joints]
            return (np.asarray(reference.q_y)[idx], np.asarray(reference.q_y_dot)[idx],
                    np.asarray(reference.q_y_ddot)[idx])
        target = ctx.null_space_target
        if target is None:
            target = ctx.model.q[[2 + j for j in ctx.ns_joints]]
            ctx.null_space_target = target.copy()
        idx = [ctx.ns_joints.index(j) for j in joints]
        return np.asarray(target)[idx], np.zeros(k), np.zeros(k)


class TaskSpaceTracking(_TaskSpaceLaw):
    """Task-space tracking controller (eq. 37, 40, 45-54); see the module docstring.

    ``step(state, reference, phase)`` takes a TaskReference (T_odom_ee,
    twist_odom, accel_odom, optional q_y for the configured null-space joints).
    """

    def step(self, state: RobotState, reference, phase: Phase):
        """See :meth:`WholeBodyLaw.step`."""
        ctx = self.ctx
        model = ctx.model
        model.update(state.q, state.q_dot)
        err = TaskErrors(ctx, reference)
        J = model.J_nu
        Jd = model.J_dot_nu
        ns = ctx.ns_joints
        qy_des, qyd_des, qydd_des = self._null_space_reference(reference, ns)
        yq = ctx.ns_q
        qy_t = _wrap_vec(model.q[yq] - qy_des)
        qy_dot = model.q_dot[yq]
        l_ns = ctx.l_ns
        qyd_ref = qyd_des - l_ns * qy_t
        qydd_ref = qydd_des - l_ns * (qy_dot - qyd_des)
        u, ud, singular = solve_split(
            J, Jd, ctx.x_cols, yq, err.b, err.b_dot, qyd_ref, qydd_ref
        )
        if phase is Phase.TRACKING:
            pref = ctx.resolver.resolve(u[:3], ud[:3], ctx.dt)
        else:
            pref = ctx.resolver.project(u[:3], ud[:3], ctx.length)
        v_ref = np.empty(7)
        v_ref_dot = np.empty(7)
        v_ref[0] = pref.v
        v_ref[1:] = u[3:]
        v_ref_dot[0] = pref.v_dot
        v_ref_dot[1:] = ud[3:]
        return self._finish(
            state, reference, phase, err, pref, v_ref, v_ref_dot,
            ctx.ns_v, qy_t, l_ns, ctx.g_ns, singular,
        )


__all__ = [
    'TaskErrors',
    'TaskSpaceTracking',
    'task_wrench',
]
