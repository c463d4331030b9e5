"""The 1 kHz fast paths equal their reference forms (numpy matrix forms, general routines)."""

import math

import numpy as np
import pytest
from scipy.linalg import lapack

from rover_wbc.controller_config import ControllerConfig
from rover_wbc.controllers import orientation_error as so3
from rover_wbc.controllers.base import pose_error
from rover_wbc.controllers.coordinate_splitting import solve_split, solve_split_lists
from rover_wbc.controllers.damping import DoubleDiagonalizationDamping
from rover_wbc.controllers.kinematic_condition import PlatformReference
from rover_wbc.controllers.platform_torque_mode import PlatformTorqueMode
from rover_wbc.controllers.task_space_tracking import TaskErrors, task_wrench
from rover_wbc.exceptions import (
    InfeasibleError,
    NonFiniteError,
    ShapeError,
    check_matrix,
    check_scalar,
    check_vector,
)
from rover_wbc.ideal_plant import IdealPlant
from rover_wbc.steering_kinematics import SteeringKinematics
from rover_wbc.trajectories import TaskReference, minimum_jerk_task
from rover_wbc.whole_body_controller import WholeBodyController, _command_is_finite
from rover_wbc.whole_body_model import WholeBodyModel

Q0 = np.array([0.0, 0.0, 0.0, 0.0, 2.9, 1.3, -2.07, 1.4, 0.0])


def _random_state(rng):
    q = Q0 + rng.normal(0.0, 0.3, 9)
    q[:2] = rng.uniform(-2.0, 2.0, 2)
    q[2] = rng.uniform(-math.pi, math.pi)
    return q, rng.normal(0.0, 0.5, 9)


def _context(description, **params):
    cfg = ControllerConfig.default()
    if params:
        cfg = cfg.with_parameters(params)
    return WholeBodyController(WholeBodyModel(description), cfg).context


# ---------------------------------------------------------------- split

def test_solve_split_lists_equals_solve_split(description, rng):
    ctx = _context(description)
    model = ctx.model
    for _ in range(30):
        model.update(*_random_state(rng))
        J, Jd = model.J_nu, model.J_dot_nu
        b, bd = rng.normal(size=6), rng.normal(size=6)
        r, rd = rng.normal(size=3), rng.normal(size=3)
        u, ud, sing = solve_split(J, Jd, ctx.x_cols, ctx.ns_q, b, bd, r, rd)
        ul, udl, sing_l = solve_split_lists(
            J, Jd, ctx.x_cols, ctx.ns_q, b.tolist(), bd.tolist(), r.tolist(), rd.tolist()
        )
        assert sing_l == sing
        np.testing.assert_allclose(ul, u, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(udl, ud, rtol=1e-10, atol=1e-12)


def test_solve_split_lists_takes_the_fallback_when_singular(rng):
    J = rng.normal(size=(6, 9))
    J[:, 1] = J[:, 0]  # x columns 0 and 1 equal: the 6x6 block is singular
    x, y = np.array([0, 1, 2, 3, 4, 5]), np.array([6, 7, 8])
    b, bd, r, rd = rng.normal(size=6), rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
    u, ud, sing = solve_split(J, J, x, y, b, bd, r, rd)
    ul, udl, sing_l = solve_split_lists(J, J, x, y, list(b), list(bd), list(r), list(rd))
    assert sing and sing_l
    np.testing.assert_allclose(ul, u, rtol=1e-12)
    np.testing.assert_allclose(udl, ud, rtol=1e-12)


# ---------------------------------------------------------------- damping

def _dd_reference(M, J_t, k_x, zeta, ns, g_ns, floor):
    """Double diagonalization as in ref. [40]: Cholesky, L⁻¹KL⁻ᵀ = VΛVᵀ, Q = LV."""
    K = J_t.T @ (k_x[:, None] * J_t)
    for j, g in zip(ns, g_ns):
        K[j, j] += g
    L, _ = lapack.dpotrf(M, lower=1)
    Linv, _ = lapack.dtrtri(L, lower=1)
    lam, V, _ = lapack.dsyevd(Linv @ K @ Linv.T)
    B = L @ V
    return (B * (2.0 * zeta * np.sqrt(np.maximum(lam, 0.0)))) @ B.T + np.diag(floor)


def test_double_diagonalization_equals_the_cholesky_eigen_form(description, rng):
    ctx = _context(description)
    dd = ctx.damping
    assert isinstance(dd, DoubleDiagonalizationDamping)
    floor = np.array([dd.config.floor_platform] + [dd.config.floor_arm] * 6)
    for _ in range(20):
        ctx.model.update(*_random_state(rng))
        beta, kappa = rng.uniform(-1.0, 1.0), rng.uniform(-0.5, 0.5)
        M = ctx.mass_matrix(beta, kappa)
        J_t = ctx.task_jacobian(ctx.model.J_nu, beta, kappa)
        H = dd.task_space(M, J_t, ctx.k_x, 0.7, ctx.ns_v, ctx.g_ns, 0.7)
        H_ref = _dd_reference(M, J_t, ctx.k_x, 0.7, ctx.ns_v, ctx.g_ns, floor)
        np.testing.assert_allclose(H, H_ref, rtol=1e-9, atol=1e-9 * np.abs(H_ref).max())
        # Per-axis ratios, all equal: the mode assignment does not matter.
        H_axes = dd.task_space(M, J_t, ctx.k_x, np.full(6, 0.7), ctx.ns_v, ctx.g_ns, 0.7)
        np.testing.assert_allclose(H_axes, H_ref, rtol=1e-9, atol=1e-9 * np.abs(H_ref).max())


def test_double_diagonalization_rejects_an_indefinite_inertia(description):
    dd = _context(description).damping
    M = np.eye(7)
    M[3, 3] = -1.0
    with pytest.raises(InfeasibleError, match=r'not positive definite \(dpotrf info 4\)'):
        dd.task_space(M, np.ones((6, 7)), np.ones(6), 0.7, (4, 5, 6), np.ones(3), 0.7)


# ---------------------------------------------------------------- torque law pieces

def test_feedforward_equals_the_matrix_form(description, rng):
    ctx = _context(description)
    m = ctx.model
    for _ in range(10):
        m.update(*_random_state(rng))
        ref = PlatformReference(*rng.normal(size=6))
        v_ref, v_ref_dot = rng.normal(size=7), rng.normal(size=7)
        cb, sb = math.cos(ref.beta), math.sin(ref.beta)
        S = np.zeros((9, 7))
        S[:3, 0] = (cb, sb, ref.kappa)
        S[3:, 1:] = np.eye(6)
        Sd = np.zeros((9, 7))
        Sd[:3, 0] = (-sb * ref.beta_dot, cb * ref.beta_dot, ref.kappa_dot)
        expected = S.T @ (m.M_nu @ (S @ v_ref_dot + Sd @ v_ref) + m.C_nu @ S @ v_ref + m.g_nu)
        np.testing.assert_allclose(ctx.feedforward(ref, v_ref, v_ref_dot), expected,
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(ctx.feedforward(ref, list(v_ref), list(v_ref_dot)),
                                   expected, rtol=1e-12, atol=1e-12)


def test_task_errors_equal_the_numpy_form(description, rng):
    ctx = _context(description)
    m = ctx.model
    for _ in range(10):
        m.update(*_random_state(rng))
        T_des = np.array(m.T_odom_ee)
        T_des[:3, 3] += rng.normal(0.0, 0.05, 3)
        T_des[:3, :3] = T_des[:3, :3] @ so3_exp(rng.normal(0.0, 0.3, 3))
        twist, accel = rng.normal(size=6), rng.normal(size=6)
        ref = TaskReference(t=0.0, T_odom_ee=T_des, twist_odom=twist, accel_odom=accel)
        err = TaskErrors(ctx, ref)
        R_e = m.R_odom_ee @ T_des[:3, :3].T
        e = np.array(so3.rotation_vector(R_e))
        np.testing.assert_allclose(err.x_tilde, pose_error(m.T_odom_ee, T_des), atol=1e-13)
        omega_x = ctx.omega_x
        w_d = R_e @ twist[3:]
        Oe = omega_x[3:] * e
        b_ref = np.concatenate((twist[:3] - omega_x[:3] * err.x_tilde[:3],
                                w_d - np.array(so3.left_jacobian_times(e, Oe))))
        np.testing.assert_allclose(err.b, b_ref, atol=1e-12)
        x_dot = m.J_nu @ m.nu
        e_dot = np.array(so3.left_jacobian_inverse_times(e, x_dot[3:] - w_d))
        extra = np.cross(x_dot[3:], w_d) + R_e @ accel[3:]
        bd_rot = (extra - np.array(so3.left_jacobian_dot_times(e, e_dot, Oe))
                  - np.array(so3.left_jacobian_times(e, omega_x[3:] * e_dot)))
        bd_ref = np.concatenate((accel[:3] - omega_x[:3] * (x_dot[:3] - twist[:3]), bd_rot))
        np.testing.assert_allclose(err.b_dot, bd_ref, atol=1e-11)
        f = task_wrench(ctx, err)
        k = ctx.k_x
        np.testing.assert_allclose(f[:3], k[:3] * err.x_tilde[:3], atol=1e-12)
        np.testing.assert_allclose(
            f[3:], so3.left_jacobian_inverse_transpose_times(e, k[3:] * e), atol=1e-12)


def so3_exp(w):
    """Rotation matrix of the rotation vector w (Rodrigues)."""
    t = float(np.linalg.norm(w))
    if t < 1e-12:
        return np.eye(3)
    k = np.asarray(w) / t
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * K @ K


def test_clip_arm_equals_np_clip(geometry):
    mode = PlatformTorqueMode(SteeringKinematics(geometry), ControllerConfig.default().limits)
    lim = mode._arm_max
    cases = [np.zeros(6), np.array([40.0, -40.0, 1.0, 7.0, -7.0, 0.5]),
             np.array([np.nan, 0, 0, 0, 0, 0]), np.array([np.inf, -np.inf, 0, 0, 0, 0]),
             np.arange(6), lim.copy()]
    for tau in cases:
        out, clipped = mode.clip_arm(tau)
        ref = np.clip(tau, -lim, lim)
        np.testing.assert_array_equal(out, ref)
        assert clipped == bool((ref != tau).any())
        assert out.dtype == np.float64


def test_diagnostics_are_consistent_with_the_model(description):
    """Energies and errors of the (list-based) torque law against the matrix forms."""
    model = WholeBodyModel(description)
    ctrl = WholeBodyController(model, ControllerConfig.default())
    plant = IdealPlant(WholeBodyModel(description), Q0)
    ctrl.reset(plant.state())
    T0 = ctrl.current_reference.T_odom_ee
    T1 = np.array(T0)
    T1[:3, 3] += (0.2, 0.1, 0.0)
    ctrl.set_trajectory(minimum_jerk_task(T0, T1, 0.5, t0=0.0))
    ctx = ctrl.context
    for k in range(300):
        cmd, d = ctrl.step(plant.state())
        assert _command_is_finite(cmd)
        if k % 50 == 49:
            M = ctx.mass_matrix(d.beta_ref, d.kappa_ref)
            assert d.V_kin == pytest.approx(0.5 * d.s @ M @ d.s, rel=1e-12, abs=1e-15)
            assert d.V_pot == pytest.approx(0.5 * d.x_tilde @ (ctx.k_x * d.x_tilde), rel=1e-12)
            np.testing.assert_allclose(d.x_tilde, pose_error(d.T_odom_ee, d.T_odom_ee_des),
                                       atol=1e-13)
            assert d.V == pytest.approx(d.V_kin + d.V_pot + d.V_ns, rel=1e-14)
            for arr in (d.s, d.tau, d.q_tilde, d.x_tilde, cmd.arm_torques):
                assert not arr.flags.writeable
        plant.apply(cmd, d, 1e-3)


def test_command_finiteness_check():
    class Cmd:
        steering_angles = np.zeros(4)
        steering_rates = np.zeros(4)
        wheel_torques = np.full(4, 1e308)  # finite entries whose sum overflows
        wheel_rates = np.zeros(4)
        arm_torques = np.zeros(6)

    assert _command_is_finite(Cmd)
    Cmd.arm_torques = np.array([0, 0, np.nan, 0, 0, 0])
    assert not _command_is_finite(Cmd)


# ---------------------------------------------------------------- input checks

@pytest.mark.parametrize('value', [
    [1.0, 2.0, 3.0], np.array([1, 2, 3], dtype=np.int32), np.array([1e308, 1e308, 1.0]),
    np.arange(3.0), np.arange(6.0)[::2],
])
def test_check_vector_accepts_and_copies(value):
    out = check_vector('v', value, 3)
    np.testing.assert_array_equal(out, np.asarray(value, dtype=float))
    assert out.dtype == np.float64 and not out.flags.writeable
    assert out is not value and not np.shares_memory(out, np.asarray(value))


@pytest.mark.parametrize(('value', 'error', 'match'), [
    ([1.0, np.nan, 3.0], NonFiniteError, r'index \(1,\)'),
    (np.array([np.inf, -np.inf, 0.0]), NonFiniteError, r'\(0,\), \(1,\)'),
    ([1.0, 2.0], ShapeError, 'expected shape'),
    ('abc', ShapeError, 'numeric'),
])
def test_check_vector_rejects(value, error, match):
    with pytest.raises(error, match=match):
        check_vector('v', value, 3)


def test_check_matrix_and_scalar():
    big = np.full((8, 9), 1e308)  # sum overflows, entries finite
    np.testing.assert_array_equal(check_matrix('m', big, (8, 9)), big)
    with pytest.raises(NonFiniteError, match=r'\(7, 8\)'):
        bad = np.zeros((8, 9))
        bad[7, 8] = np.nan
        check_matrix('m', bad, (8, 9))
    assert check_scalar('s', 2) == 2.0 and isinstance(check_scalar('s', np.float32(1.5)), float)
    for bad in (math.nan, math.inf, np.float64('nan')):
        with pytest.raises(NonFiniteError):
            check_scalar('s', bad)
    with pytest.raises(ShapeError):
        check_scalar('s', [1.0])
