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
from operator import mul, sub

import numpy as np

from rover_wbc.controller_diagnostics import ControllerDiagnostics
from rover_wbc.controllers import orientation_error as so3
from rover_wbc.controllers.base import WholeBodyLaw
from rover_wbc.controllers.context import ControllerContext
from rover_wbc.controllers.coordinate_splitting import solve_split_lists
from rover_wbc.controllers.kinematic_condition import PlatformReference
from rover_wbc.robot_state import ControlMode, Phase, PlatformMode, RobotState

_TWO_PI = 2.0 * math.pi


def _wrap_vec(x: np.ndarray) -> np.ndarray:
    return x - _TWO_PI * np.floor((x + math.pi) / _TWO_PI)


def _wrap(x: float) -> float:
    """Scalar :func:`_wrap_vec`: x − 2π·floor((x + π)/2π), the same operations in floats."""
    return x - _TWO_PI * math.floor((x + math.pi) / _TWO_PI)


class TaskErrors:
    """Task errors and the right-hand sides of the kinematic condition for one cycle.

    Attributes:
        x_tilde: (p̃, e) (6,).
        b: ẋ_des − Ω_x x̃ in the form of the module docstring (6,).
        b_dot: Its time derivative (6,).
        b_list, b_dot_list: The same as 6-tuples of floats.
        x_dot: Measured end-effector twist J_ν ν (6,).
        x_list: x̃ as a 6-tuple of floats.
        e: Rotation error as a 3-tuple.
    """

    __slots__ = ('x_tilde', 'x_list', 'b_list', 'b_dot_list', 'x_dot', 'e', 'coeffs')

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
        xd = x_dot.tolist()
        td = reference.T_odom_ee.tolist()
        (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = model.R_odom_ee.tolist()
        (d00, d01, d02, pd0), (d10, d11, d12, pd1), (d20, d21, d22, pd2) = td[0], td[1], td[2]
        # R_e = R R_desᵀ, row-major.
        re = (
            a00 * d00 + a01 * d01 + a02 * d02, a00 * d10 + a01 * d11 + a02 * d12,
            a00 * d20 + a01 * d21 + a02 * d22,
            a10 * d00 + a11 * d01 + a12 * d02, a10 * d10 + a11 * d11 + a12 * d12,
            a10 * d20 + a11 * d21 + a12 * d22,
            a20 * d00 + a21 * d01 + a22 * d02, a20 * d10 + a21 * d11 + a22 * d12,
            a20 * d20 + a21 * d21 + a22 * d22,
        )
        e = so3.rotation_vector_flat(re)
        p = model.p_odom_ee.tolist()
        o0, o1, o2, o3, o4, o5 = ctx.omega_x_list
        pt = (p[0] - pd0, p[1] - pd1, p[2] - pd2)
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
            tw0, tw1, tw2, wd0, wd1, wd2 = reference.twist_odom.tolist()
            ac0, ac1, ac2, ad0, ad1, ad2 = reference.accel_odom.tolist()
            tw, acc = (tw0, tw1, tw2), (ac0, ac1, ac2)
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = re
            w_d = (r00 * wd0 + r01 * wd1 + r02 * wd2, r10 * wd0 + r11 * wd1 + r12 * wd2,
                   r20 * wd0 + r21 * wd1 + r22 * wd2)  # R_e ω_des
            alpha_d = (r00 * ad0 + r01 * ad1 + r02 * ad2, r10 * ad0 + r11 * ad1 + r12 * ad2,
                       r20 * ad0 + r21 * ad1 + r22 * ad2)  # R_e ω̇_des
            rel = (omega[0] - w_d[0], omega[1] - w_d[1], omega[2] - w_d[2])
            wxw = so3.cross(omega, w_d)
            extra = (wxw[0] + alpha_d[0], wxw[1] + alpha_d[1], wxw[2] + alpha_d[2])
        e_dot = so3.left_jacobian_inverse_times(e, rel, co)
        Oed = (o3 * e_dot[0], o4 * e_dot[1], o5 * e_dot[2])
        dJOe = so3.left_jacobian_dot_times(e, e_dot, Oe, co)
        JOed = so3.left_jacobian_times(e, Oed, co)
        self.b_list = (
            tw[0] - o0 * pt[0], tw[1] - o1 * pt[1], tw[2] - o2 * pt[2],
            w_d[0] - JOe[0], w_d[1] - JOe[1], w_d[2] - JOe[2],
        )
        self.b_dot_list = (
            acc[0] - o0 * (xd[0] - tw[0]), acc[1] - o1 * (xd[1] - tw[1]),
            acc[2] - o2 * (xd[2] - tw[2]),
            extra[0] - dJOe[0] - JOed[0], extra[1] - dJOe[1] - JOed[1],
            extra[2] - dJOe[2] - JOed[2],
        )
        self.x_list = pt + e
        self.x_tilde = np.array(self.x_list)
        self.x_dot = x_dot
        self.e = e
        self.coeffs = co

    @property
    def b(self) -> np.ndarray:
        """ẋ_des − Ω_x x̃ (6,) (a new array per access)."""
        return np.array(self.b_list)

    @property
    def b_dot(self) -> np.ndarray:
        """Time derivative of :attr:`b` (6,) (a new array per access)."""
        return np.array(self.b_dot_list)


def task_wrench(ctx: ControllerContext, err: TaskErrors) -> np.ndarray:
    """F = (K_trans p̃, J_l(e)⁻ᵀ K_rot e) (6,), so that J_aᵀK_x x̃ = J_νᵀ f."""
    k0, k1, k2, k3, k4, k5 = ctx.k_x_list
    x = err.x_list
    e = err.e
    fr = so3.left_jacobian_inverse_transpose_times(
        e, (k3 * e[0], k4 * e[1], k5 * e[2]), err.coeffs
    )
    return np.array((k0 * x[0], k1 * x[1], k2 * x[2], fr[0], fr[1], fr[2]))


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
        V_dot_model is eq. 54) or is zero (impedance: V̇ = −sᵀHs). The vectors
        (v_ref, v_ref_dot (7,), qy_t, l_ns, g_ns (k,)) may be arrays or float
        sequences; the small-vector arithmetic runs on Python floats (1 kHz path).
        """
        ctx = self.ctx
        model = ctx.model
        beta, kappa = pref.beta, pref.kappa
        vr = v_ref.tolist() if isinstance(v_ref, np.ndarray) else list(v_ref)
        v = ctx.measured_v(beta, kappa, self._v)
        vl = v.tolist()
        svl = list(map(sub, vl, vr))
        sv = np.array(svl)
        M = ctx.mass_matrix(beta, kappa)
        Jt = ctx.task_jacobian(model.J_nu, beta, kappa)
        fK = (Jt.T @ task_wrench(ctx, err)).tolist()
        qt = qy_t.tolist() if isinstance(qy_t, np.ndarray) else list(qy_t)
        gl = g_ns.tolist() if isinstance(g_ns, np.ndarray) else list(g_ns)
        ll = l_ns.tolist() if isinstance(l_ns, np.ndarray) else list(l_ns)
        gq = list(map(mul, gl, qt))
        for j, x in zip(ns_v, gq, strict=True):
            fK[j] += x
        H = ctx.damping_matrix(
            lambda: ctx.damping.task_space(
                M, Jt, ctx.k_x, ctx.zeta_x, ns_v, g_ns, ctx.zeta_ns
            )
        )
        ff = ctx.feedforward(pref, v_ref, v_ref_dot).tolist()
        wgc_in = ctx.wgc_input(v, pref.v, M, pref)
        tau_wgc = ctx.wgc.force(wgc_in)
        MH = (np.concatenate((M, H)) @ sv).tolist()  # M s and H s
        Ms, Hs = MH[:7], MH[7:]
        if ctx.platform_mode is PlatformMode.VELOCITY:  # eq. 33: s_v taken as 0
            h0 = H[:, 0].tolist()
            s0 = svl[0]
            hs = [h - c * s0 for h, c in zip(Hs, h0)]
        else:
            hs = Hs
        tl = list(map(sub, ff, fK))
        tl[0] -= tau_wgc
        tau = np.array(list(map(sub, tl, hs)))
        out = ctx.finish(tau, pref, wgc_in)
        x = err.x_list
        kx = list(map(mul, ctx.k_x_list, x))
        V_kin = 0.5 * sum(map(mul, svl, Ms))
        V_pot = 0.5 * sum(map(mul, x, kx))
        V_ns = 0.5 * sum(map(mul, qt, gq))
        V_dot = -sum(map(mul, svl, Hs))
        if kinematic:  # eq. 54; with v_ref = 0 (impedance) only the damping term remains
            V_dot -= (sum(map(mul, kx, map(mul, ctx.omega_x_list, x)))
                      + sum(map(mul, gq, map(mul, ll, qt))))
        q_tilde = [0.0] * 9
        for j, t in zip(ns_v, qt):
            q_tilde[2 + j] = t
        beta_m, kappa_m = ctx.measured_parameters()
        diag = ControllerDiagnostics._unchecked(
            stamp=state.stamp,
            phase=phase,
            platform_mode=ctx.platform_mode,
            control_mode=ControlMode.TASK,
            x_tilde=err.x_tilde,
            q_tilde=np.array(q_tilde),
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
            v=vl[0],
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
        ctx.update_model(state)
        err = TaskErrors(ctx, reference)
        qy_des, qyd_des, qydd_des = self._null_space_lists(reference)
        ql = model._q_list
        qdl = model._q_dot_list
        qy_t = []
        qyd_ref = []
        qydd_ref = []
        for i, ln, d, dd, ddd in zip(ctx.ns_q_list, ctx.l_ns_list, qy_des, qyd_des, qydd_des,
                                     strict=True):
            t = _wrap(ql[i] - d)
            qy_t.append(t)
            qyd_ref.append(dd - ln * t)
            qydd_ref.append(ddd - ln * (qdl[i] - dd))
        ul, udl, singular = solve_split_lists(
            model.J_nu, model.J_dot_nu, ctx.x_cols, ctx.ns_q, err.b_list, err.b_dot_list,
            qyd_ref, qydd_ref,
        )
        if phase is Phase.TRACKING:
            pref = ctx.resolver.resolve(ul[:3], udl[:3], ctx.dt)
        else:
            pref = ctx.resolver.project(ul[:3], udl[:3], ctx.length)
        v_ref = [pref.v, *ul[3:]]
        v_ref_dot = [pref.v_dot, *udl[3:]]
        return self._finish(
            state, reference, phase, err, pref, v_ref, v_ref_dot,
            ctx.ns_v, qy_t, ctx.l_ns_list, ctx.g_ns, singular,
        )

    def _null_space_lists(self, reference) -> tuple:
        """:meth:`_null_space_reference` for all configured null-space joints, as lists."""
        if reference.q_y is not None:
            k = len(self.ctx.ns_joints)
            return (np.asarray(reference.q_y).tolist()[:k],
                    np.asarray(reference.q_y_dot).tolist()[:k],
                    np.asarray(reference.q_y_ddot).tolist()[:k])
        target = self.ctx.null_space_target
        k = len(self.ctx.ns_joints)
        if target is not None and len(target) == k:  # the held target, no rates
            return np.asarray(target).tolist(), [0.0] * k, [0.0] * k
        des, d, dd = self._null_space_reference(reference, self.ctx.ns_joints)
        return des.tolist(), d.tolist(), dd.tolist()


__all__ = [
    'TaskErrors',
    'TaskSpaceTracking',
    'task_wrench',
]
