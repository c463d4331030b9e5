"""WholeBodyModel: inertia, Coriolis, Jacobians and the constraint-consistent terms (eq. 1-5)."""

import math

import numpy as np
import pinocchio as pin
import pytest

from rover_wbc.exceptions import ConfigError, NonFiniteError, ShapeError
from rover_wbc.names import ARM_JOINTS, STEER_JOINTS
from rover_wbc.steering_kinematics import SteeringKinematics
from rover_wbc.whole_body_model import WholeBodyModel


def random_state(rng, scale=1.0):
    q = np.empty(9)
    q[:2] = rng.uniform(-2.0, 2.0, 2)
    q[2] = rng.uniform(-math.pi, math.pi)
    q[3] = rng.uniform(-math.pi, math.pi)
    q[4] = rng.uniform(1.0, 5.2)  # joint 2 range 47-313 deg
    q[5] = rng.uniform(0.5, 5.8)  # joint 3 range 19-341 deg
    q[6:] = rng.uniform(-math.pi, math.pi, 3)
    return q, scale * rng.normal(size=9)


def fd_along(model, q, qd, fn, h=1e-6):
    """Central difference of fn(model) along the motion q(t) = q + t qd."""
    model.update(q + h * qd, qd)
    a = np.array(fn(model))
    model.update(q - h * qd, qd)
    b = np.array(fn(model))
    model.update(q, qd)
    return (a - b) / (2 * h)


@pytest.mark.parametrize('seed', range(6))
def test_mass_matrix_symmetric_positive_definite(wb_model, seed):
    rng = np.random.default_rng(seed)
    q, qd = random_state(rng)
    wb_model.update(q, qd)
    M = wb_model.M_bar
    assert np.allclose(M, M.T, atol=1e-12)
    assert np.linalg.eigvalsh(M).min() > 1e-4
    beta, kappa = rng.uniform(-3, 3), rng.uniform(-2, 2)
    Mc, _, _ = wb_model.constraint_consistent(beta, kappa)
    assert np.allclose(Mc, Mc.T, atol=1e-12)
    assert np.linalg.eigvalsh(Mc).min() > 1e-4


@pytest.mark.parametrize('seed', range(6))
def test_mbar_dot_minus_two_cbar_is_skew(wb_model, seed):
    rng = np.random.default_rng(100 + seed)
    q, qd = random_state(rng)
    wb_model.update(q, qd)
    C = wb_model.C_bar.copy()
    Md = fd_along(wb_model, q, qd, lambda m: m.M_bar)
    N = Md - 2.0 * C
    assert np.abs(N + N.T).max() < 1e-6 * max(1.0, np.abs(Md).max())
    # C̄ q̇ is the Coriolis/centrifugal force: RNEA with zero acceleration, minus gravity.
    assert np.allclose(C @ qd, _nle_paper(wb_model, q, qd) - wb_model.g_bar, atol=1e-9)


def _nle_paper(model, q, qd):
    """Nonlinear effects C̄q̇ + ḡ in paper coordinates from pinocchio's RNEA."""
    pm, data = model.pin_model, model.pin_model.createData()
    qp = model.pin_configuration(q)
    c, s = math.cos(q[2]), math.sin(q[2])
    nu = np.concatenate(([c * qd[0] + s * qd[1], -s * qd[0] + c * qd[1]], qd[2:]))
    # Paper EOM: Tᵀ(M_ν ν̇ + C_ν ν + g_ν) with ν̇ = Ṫ q̇ for q̈ = 0.
    thd = qd[2]
    nu_dot = np.zeros(9)
    nu_dot[0] = thd * (-s * qd[0] + c * qd[1])
    nu_dot[1] = thd * (-c * qd[0] - s * qd[1])
    f = pin.rnea(pm, data, qp, nu, nu_dot)
    out = f.copy()
    out[0] = c * f[0] - s * f[1]
    out[1] = s * f[0] + c * f[1]
    return out


@pytest.mark.parametrize('seed', range(4))
def test_constraint_consistent_m_dot_minus_two_c_is_skew(wb_model, seed):
    """Ṁ − 2C skew for M = SᵀM̄S, C = SᵀM̄Ṡ + SᵀC̄S along a motion q̇ = S(ϕ)v with ϕ(t)."""
    rng = np.random.default_rng(200 + seed)
    q, _ = random_state(rng)
    beta, kappa = rng.uniform(-2, 2), rng.uniform(-1.5, 1.5)
    bd, kd = rng.normal(), rng.normal()
    v = rng.normal(size=7)

    def qdot(b, k):
        S = np.zeros((9, 7))
        S[0, 0], S[1, 0], S[2, 0] = math.cos(q[2] + b), math.sin(q[2] + b), k
        S[3:, 1:] = np.eye(6)
        return S @ v

    h = 1e-6
    qd = qdot(beta, kappa)
    wb_model.update(q + h * qd, qd)
    Mp, _, _ = wb_model.constraint_consistent(beta + h * bd, kappa + h * kd)
    wb_model.update(q - h * qd, qd)
    Mm, _, _ = wb_model.constraint_consistent(beta - h * bd, kappa - h * kd)
    wb_model.update(q, qd)
    _, C, _ = wb_model.constraint_consistent(beta, kappa, bd, kd)
    N = (Mp - Mm) / (2 * h) - 2.0 * C
    assert np.abs(N + N.T).max() < 1e-5


@pytest.mark.parametrize('seed', range(6))
def test_jacobian_and_its_derivative_match_finite_differences(wb_model, seed):
    rng = np.random.default_rng(300 + seed)
    q, qd = random_state(rng)
    h = 1e-6
    wb_model.update(q, qd)
    J, Jd, T0 = wb_model.J.copy(), wb_model.J_dot.copy(), wb_model.T_odom_ee
    wb_model.update(q + h * qd, qd)
    Tp, Jp = wb_model.T_odom_ee, wb_model.J.copy()
    wb_model.update(q - h * qd, qd)
    Tm, Jm = wb_model.T_odom_ee, wb_model.J.copy()
    p_dot = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
    W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T
    omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
    assert np.allclose(J @ qd, np.concatenate((p_dot, omega)), atol=1e-7)
    assert np.allclose((Jp - Jm) / (2 * h), Jd, atol=1e-7)


def test_body_forms_equal_paper_forms(wb_model, rng):
    """S_bᵀM_νS_b etc. equal SᵀM̄S, SᵀM̄Ṡ + SᵀC̄S, Sᵀḡ with the paper's S (eq. 5)."""
    steering = SteeringKinematics(wb_model.description.geometry)
    for _ in range(4):
        q, _ = random_state(rng)
        beta, kappa, bd, kd = rng.uniform(-2, 2), rng.uniform(-1, 1), rng.normal(), rng.normal()
        v = rng.normal(size=7)
        S = steering.velocity_map(q, (beta, kappa))
        qd = S @ v
        wb_model.update(q, qd)
        assert np.allclose(S, wb_model.S(beta, kappa))
        Sd = steering.velocity_map_derivative(q, (beta, kappa), qd, (bd, kd))
        assert np.allclose(Sd, wb_model.S_dot(beta, kappa, bd, kd))
        M, C, g = wb_model.constraint_consistent(beta, kappa, bd, kd)
        Mb, Cb, gb = wb_model.M_bar, wb_model.C_bar, wb_model.g_bar
        assert np.allclose(M, S.T @ Mb @ S, atol=1e-10)
        assert np.allclose(C, S.T @ Mb @ Sd + S.T @ Cb @ S, atol=1e-10)
        assert np.allclose(g, S.T @ gb, atol=1e-10)


def test_reduced_model_matches_full_model_with_locked_joints(wb_model, rng):
    """Locking steering/drive joints lumps their masses; M̄ equals the full model's block."""
    full = wb_model.full_pin_model
    data = full.createData()
    assert math.isclose(wb_model.total_mass, pin.computeTotalMass(full))
    q, _ = random_state(rng)
    wb_model.update(q, np.zeros(9))
    qf = pin.neutral(full)
    qf[:4] = (q[0], q[1], math.cos(q[2]), math.sin(q[2]))
    vidx = [0, 1, 2]
    for k, name in enumerate(ARM_JOINTS):
        j = full.joints[full.getJointId(name)]
        qf[j.idx_q] = q[3 + k]
        vidx.append(j.idx_v)
    Mf = pin.crba(full, data, qf)
    assert np.allclose(Mf[np.ix_(vidx, vidx)], wb_model.M_nu, atol=1e-10)
    gf = pin.computeGeneralizedGravity(full, data, qf)
    assert np.allclose(gf[vidx], wb_model.g_nu, atol=1e-10)
    pin.framesForwardKinematics(full, data, qf)
    T = data.oMf[full.getFrameId(wb_model.pin_model.frames[wb_model.ee_frame_id].name)]
    assert np.allclose(T.homogeneous, wb_model.T_odom_ee, atol=1e-12)
    assert all(full.existJointName(n) for n in STEER_JOINTS)


def test_update_rejects_bad_input(wb_model):
    with pytest.raises(ShapeError, match='q'):
        wb_model.update(np.zeros(8), np.zeros(9))
    q = np.zeros(9)
    q[4] = np.nan
    with pytest.raises(NonFiniteError, match=r'q: non-finite entries at index \(4,\)'):
        wb_model.update(q, np.zeros(9))
    qd = np.zeros(9)
    qd[0] = np.inf
    with pytest.raises(NonFiniteError, match='q_dot'):
        wb_model.update(np.zeros(9), qd)


def test_model_rejects_bad_description_and_use_before_update(description):
    with pytest.raises(ConfigError, match='RobotDescription'):
        WholeBodyModel('not a description')
    with pytest.raises(ConfigError, match='ee_frame'):
        WholeBodyModel(description, ee_frame='no_such_frame')
    m = WholeBodyModel(description)
    with pytest.raises(ConfigError, match='update'):
        _ = m.M_nu


def test_update_equals_the_reference_calls(wb_model, rng):
    """update() (fewer pinocchio calls) = the separate calls on a fresh data, bit for bit."""
    pm, fid = wb_model.pin_model, wb_model.ee_frame_id
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    data = pm.createData()
    for _ in range(20):
        q, qd = random_state(rng)
        wb_model.update(q, qd)
        qp, nu = wb_model.pin_configuration(q), wb_model.nu
        c, s = math.cos(q[2]), math.sin(q[2])
        np.testing.assert_array_equal(nu[:2], [c * qd[0] + s * qd[1], -s * qd[0] + c * qd[1]])
        np.testing.assert_array_equal(nu[2:], qd[2:])
        pin.computeJointJacobiansTimeVariation(pm, data, qp, nu)
        pin.updateFramePlacement(pm, data, fid)
        J = pin.getFrameJacobian(pm, data, fid, lwa)
        J_dot = pin.getFrameJacobianTimeVariation(pm, data, fid, lwa)
        M = pin.crba(pm, data, qp).copy()
        pin.computeCoriolisMatrix(pm, data, qp, nu)
        g = pin.computeGeneralizedGravity(pm, data, qp)
        np.testing.assert_array_equal(wb_model.J_nu, J)
        np.testing.assert_array_equal(wb_model.J_dot_nu, J_dot)
        np.testing.assert_array_equal(wb_model.M_nu, M)
        np.testing.assert_array_equal(wb_model.C_nu, data.C)
        np.testing.assert_array_equal(wb_model.g_nu, g)
        np.testing.assert_array_equal(wb_model.T_odom_ee, data.oMf[fid].homogeneous)
        np.testing.assert_array_equal(wb_model.q, q)
        np.testing.assert_array_equal(wb_model.q_dot, qd)
        # The controller's entry point for already-checked arrays does the same.
        wb_model._update_trusted(np.array(q), np.array(qd))
        np.testing.assert_array_equal(wb_model.J_dot_nu, J_dot)
        np.testing.assert_array_equal(wb_model.C_nu, data.C)
