"""Tests of the steering kinematics (eq. 56 to 58)."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from rover_wbc.description import RoverGeometry
from rover_wbc.exceptions import (
    ConfigError,
    InfeasibleError,
    NonFiniteError,
    ShapeError,
)
from rover_wbc.steering_kinematics import SteeringKinematics

GEOMETRY = RoverGeometry()
KIN = SteeringKinematics(GEOMETRY)
LO, HI = GEOMETRY.steering_range

betas = st.floats(-math.pi, math.pi)
kappas = st.floats(-4.0, 4.0)
speeds = st.floats(-0.5, 0.5)
previous_angles = st.lists(st.floats(LO, HI), min_size=4, max_size=4)
FAST = settings(max_examples=60, deadline=None)


def _rot(theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


@FAST
@given(betas, kappas, st.one_of(st.none(), previous_angles))
def test_constraints_annihilate_the_velocity_map(beta, kappa, previous):
    """A(φ(ϕ))·σ_body(ϕ) = 0 (eq. 56 with eq. 57, 58), flips included."""
    sol = KIN.steering_angles(beta, kappa, previous)
    A = KIN.constraint_matrix(sol.angles)
    np.testing.assert_allclose(A @ KIN.sigma_body(beta, kappa), 0.0, atol=1e-12)


@FAST
@given(st.floats(-10, 10), betas, kappas)
def test_world_velocity_map_is_consistent_with_constraints(theta, beta, kappa):
    q = np.zeros(9)
    q[2] = theta
    S = KIN.velocity_map(q, (beta, kappa))
    assert S.shape == (9, 7)
    np.testing.assert_array_equal(S[3:, 1:], np.eye(6))
    np.testing.assert_array_equal(S[:3, 1:], 0.0)
    np.testing.assert_array_equal(S[3:, 0], 0.0)
    np.testing.assert_allclose(S[:3, 0], KIN.sigma(theta, beta, kappa))
    # The world-frame platform velocity, expressed in the body frame, obeys A = 0.
    twist_body = np.r_[_rot(theta).T @ S[:2, 0], S[2, 0]]
    A = KIN.constraint_matrix(KIN.steering_angles(beta, kappa).angles)
    np.testing.assert_allclose(A @ twist_body, 0.0, atol=1e-12)


@FAST
@given(betas, kappas, st.one_of(st.none(), previous_angles))
def test_angles_stay_in_range_and_rolling_matches_contact_speed(beta, kappa, previous):
    sol = KIN.steering_angles(beta, kappa, previous)
    assert np.all(sol.angles >= LO) and np.all(sol.angles <= HI)
    c = KIN.contact_directions(beta, kappa)
    for i in range(4):
        direction = np.array([math.cos(sol.angles[i]), math.sin(sol.angles[i])])
        # The contact point moves along the wheel: v·c_i = v·ρ_i·(cos φ_i, sin φ_i).
        np.testing.assert_allclose(c[i], sol.rolling[i] * direction, atol=1e-12)
        assert sol.flips[i] == math.copysign(1.0, sol.rolling[i])


def test_solution_arrays_are_read_only():
    sol = KIN.steering_angles(0.2, 0.3)
    for a in (sol.angles, sol.flips, sol.rolling, sol.held):
        assert a.shape == (4,)
        with pytest.raises(ValueError):
            a[0] = 1.0


def test_flip_branch_without_previous_prefers_small_angles():
    sol = KIN.steering_angles(math.pi, 0.0)  # driving backwards: all wheels at 0, flipped
    np.testing.assert_allclose(sol.angles, 0.0, atol=1e-12)
    np.testing.assert_array_equal(sol.flips, -1.0)
    np.testing.assert_allclose(KIN.wheel_rates(0.2, sol), -0.2 / GEOMETRY.wheel_radius)


def test_branch_continuity_sweep_has_hysteresis_and_no_flip_flop():
    """Sweep β (κ = 0, so φ_raw = β) across the upper range end and back."""
    up = np.linspace(0.0, 2.6, 521)
    path = np.r_[up, up[::-1]]
    prev = None
    angles, flips = [], []
    for beta in path:
        sol = KIN.steering_angles(beta, 0.0, prev)
        prev = sol.angles
        angles.append(sol.angles[0])
        flips.append(sol.flips[0])
    angles, flips = np.array(angles), np.array(flips)
    changes = np.flatnonzero(np.diff(flips))
    assert len(changes) == 2  # one forced flip on the way up, one on the way down
    up_at, down_at = path[changes[0] + 1], path[changes[1] + 1]
    assert up_at == pytest.approx(HI, abs=0.006)
    assert down_at == pytest.approx(LO + math.pi, abs=0.006)  # hysteresis band: range − π
    assert up_at - down_at > 0.3
    steps = np.abs(np.diff(angles))
    jumps = np.flatnonzero(steps > 0.1)
    np.testing.assert_array_equal(jumps, changes)  # angles continuous except at the flips
    np.testing.assert_allclose(steps[jumps], math.pi, atol=0.02)


def test_no_flip_flop_with_noisy_previous_angles_near_range_end(rng):
    beta0 = HI - 0.02  # just inside the upper end
    prev = KIN.steering_angles(beta0, 0.0).angles
    flips0 = KIN.steering_angles(beta0, 0.0, prev).flips
    for _ in range(300):
        beta = beta0 + rng.uniform(-0.015, 0.015)
        noisy_prev = np.clip(prev + rng.normal(0, 0.005, 4), LO, HI)
        sol = KIN.steering_angles(beta, 0.0, noisy_prev)
        np.testing.assert_array_equal(sol.flips, flips0)
        prev = sol.angles
    # The same holds inside the overlap band on the flipped branch.
    beta1 = HI + 0.1
    prev = KIN.steering_angles(beta1, 0.0).angles
    for _ in range(300):
        beta = beta1 - 0.2 + rng.uniform(-0.1, 0.1)  # back inside [LO + π, HI]
        sol = KIN.steering_angles(beta, 0.0, prev)
        np.testing.assert_array_equal(sol.flips[:2], -1.0)
        prev = sol.angles


def test_wheel_at_icr_holds_previous_angle():
    lx, ly = GEOMETRY.wheel_positions[0]
    kappa = 1.0 / math.hypot(lx, ly)
    beta = math.atan2(-lx, ly)  # c_fl = (cos β − κ l_y, sin β + κ l_x) = 0
    prev = np.array([0.3, 0.1, -0.2, 0.05])
    sol = KIN.steering_angles(beta, kappa, prev)
    assert sol.held.tolist() == [True, False, False, False]
    assert sol.angles[0] == 0.3
    assert abs(sol.rolling[0]) < 1e-9
    np.testing.assert_allclose(
        KIN.constraint_matrix(sol.angles) @ KIN.sigma_body(beta, kappa), 0.0, atol=1e-9
    )
    rates = KIN.steering_rates(beta, kappa, 0.1, 0.2, sol)
    assert rates[0] == 0.0 and np.all(np.isfinite(rates))
    torques = KIN.drive_torques(50.0, sol)
    assert np.all(np.isfinite(torques.torques)) and abs(torques.torques[0]) < 1e-8
    assert torques.tau_v_achieved == pytest.approx(50.0)
    assert KIN.steering_angles(beta, kappa).angles[0] == 0.0  # no previous: 0 rad


@FAST
@given(betas, kappas, st.floats(-300.0, 300.0))
def test_drive_split_reproduces_tau_v_with_least_norm(beta, kappa, tau_v):
    sol = KIN.steering_angles(beta, kappa)
    out = KIN.drive_torques(tau_v, sol)
    r = GEOMETRY.wheel_radius
    achieved = float(out.torques @ sol.rolling) / r
    assert achieved == pytest.approx(out.scale * tau_v, abs=1e-9)
    assert out.tau_v_achieved == pytest.approx(achieved, abs=1e-9)
    # Least norm: the pseudo-inverse solution of the single equation ρᵀτ/r = τ_v.
    least_norm = np.linalg.pinv((sol.rolling / r)[None, :]) @ [out.scale * tau_v]
    np.testing.assert_allclose(out.torques, least_norm, atol=1e-9)
    assert np.max(np.abs(out.torques)) <= GEOMETRY.drive_torque_limit + 1e-9
    assert out.saturated == (out.scale < 1.0)


def test_drive_saturation_scales_all_torques_together():
    sol = KIN.steering_angles(0.4, 0.8)
    free = KIN.drive_torques(10.0, sol)
    assert not free.saturated and free.scale == 1.0
    big = KIN.drive_torques(5000.0, sol)
    assert big.saturated and 0.0 < big.scale < 1.0
    assert np.max(np.abs(big.torques)) == pytest.approx(GEOMETRY.drive_torque_limit)
    np.testing.assert_allclose(big.torques / free.torques, big.scale * 500.0)


@FAST
@given(betas, kappas, speeds.filter(lambda v: abs(v) > 1e-3))
def test_inverse_recovers_parameters_and_twist(beta, kappa, v):
    sol = KIN.steering_angles(beta, kappa)
    rates = KIN.wheel_rates(v, sol)
    twist = KIN.body_twist_from_wheels(sol.angles, rates)
    np.testing.assert_allclose(twist, KIN.sigma_body(beta, kappa) * v, atol=1e-12)
    params = KIN.parameters_from_wheels(sol.angles, rates, previous=(beta, 0.0))
    assert not params.held
    assert math.cos(params.beta - beta) == pytest.approx(1.0, abs=1e-12)
    assert params.v == pytest.approx(v, abs=1e-12)
    assert params.kappa == pytest.approx(kappa, rel=1e-9, abs=1e-9)


def test_inverse_prefers_reversing_over_beta_jump():
    twist = KIN.sigma_body(0.0, 0.5) * -0.2  # backwards on a curve
    params = KIN.parameters_from_twist(twist, previous=(0.05, 0.5))
    assert params.beta == pytest.approx(0.0, abs=1e-12)
    assert params.v == pytest.approx(-0.2)
    assert params.kappa == pytest.approx(0.5)
    params = KIN.parameters_from_twist(twist, previous=(3.0, 0.5))
    assert params.beta == pytest.approx(math.pi)
    assert params.v == pytest.approx(0.2)
    assert params.kappa == pytest.approx(-0.5)


@pytest.mark.parametrize('twist', [(0.0, 0.0, 0.0), (1e-6, -2e-6, 0.0), (0.0, 0.0, 0.4)])
def test_inverse_near_zero_speed_keeps_previous_parameters(twist):
    params = KIN.parameters_from_twist(twist, previous=(0.7, -0.3))
    assert params.held
    assert params.beta == pytest.approx(0.7)
    assert params.kappa == -0.3
    assert abs(params.v) < 1e-5 and math.isfinite(params.v)
    params = KIN.parameters_from_twist(twist)
    assert (params.beta, params.kappa) == (0.0, 0.0)


def test_body_twist_least_squares_with_inconsistent_measurements(rng):
    sol = KIN.steering_angles(0.3, 0.4)
    rates = np.array(KIN.wheel_rates(0.3, sol))
    fit = KIN.fit_body_twist(sol.angles, rates + rng.normal(0, 0.05, 4))
    assert np.linalg.norm(fit.residual) > 0
    np.testing.assert_allclose(fit.twist_body, KIN.sigma_body(0.3, 0.4) * 0.3, atol=0.02)


def test_steering_rates_match_finite_differences(rng):
    h = 1e-6
    for _ in range(30):
        beta, kappa = rng.uniform(-math.pi, math.pi), rng.uniform(-3, 3)
        beta_dot, kappa_dot = rng.uniform(-1, 1), rng.uniform(-2, 2)
        sol = KIN.steering_angles(beta, kappa)
        plus = KIN.steering_angles(beta + h * beta_dot, kappa + h * kappa_dot, sol.angles)
        minus = KIN.steering_angles(beta - h * beta_dot, kappa - h * kappa_dot, sol.angles)
        if np.any(plus.flips != minus.flips) or np.any(np.abs(sol.rolling) < 0.05):
            continue  # a forced flip or a wheel near the ICR inside the stencil
        fd = (plus.angles - minus.angles) / (2 * h)
        analytic = KIN.steering_rates(beta, kappa, beta_dot, kappa_dot, sol)
        np.testing.assert_allclose(analytic, fd, rtol=1e-5, atol=1e-5)


def test_velocity_map_derivative_matches_finite_differences(rng):
    h = 1e-6
    for _ in range(20):
        q, q_dot = rng.normal(size=9), rng.normal(size=9)
        phi, phi_dot = rng.normal(size=2), rng.normal(size=2)
        fd = (
            KIN.velocity_map(q + h * q_dot, phi + h * phi_dot)
            - KIN.velocity_map(q - h * q_dot, phi - h * phi_dot)
        ) / (2 * h)
        S_dot = KIN.velocity_map_derivative(q, phi, q_dot, phi_dot)
        np.testing.assert_allclose(S_dot, fd, atol=1e-8)


def test_rolling_and_constraint_matrices_describe_contact_velocity(rng):
    angles = rng.uniform(LO, HI, 4)
    twist = rng.normal(size=3)
    R, A = KIN.rolling_matrix(angles), KIN.constraint_matrix(angles)
    for i, (lx, ly) in enumerate(GEOMETRY.wheel_positions):
        contact = np.array([twist[0] - twist[2] * ly, twist[1] + twist[2] * lx])
        along = np.array([math.cos(angles[i]), math.sin(angles[i])])
        lateral = np.array([-math.sin(angles[i]), math.cos(angles[i])])
        assert R[i] @ twist == pytest.approx(along @ contact)
        assert A[i] @ twist == pytest.approx(lateral @ contact)


# --- bad input -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ('call', 'error'),
    [
        (lambda: KIN.steering_angles(float('nan'), 0.0), NonFiniteError),
        (lambda: KIN.steering_angles(0.0, float('inf')), NonFiniteError),
        (lambda: KIN.steering_angles(0.0, 0.0, [0.0, 0.0, 0.0]), ShapeError),
        (lambda: KIN.steering_angles(0.0, 0.0, [0.0, np.nan, 0.0, 0.0]), NonFiniteError),
        (lambda: KIN.steering_angles(np.array([0.1, 0.2]), 0.0), ShapeError),
        (lambda: KIN.constraint_matrix(np.zeros(3)), ShapeError),
        (lambda: KIN.velocity_map(np.zeros(8), (0, 0)), ShapeError),
        (lambda: KIN.velocity_map(np.zeros(9), (0, np.nan)), NonFiniteError),
        (lambda: KIN.velocity_map_derivative(np.zeros(9), (0, 0), np.zeros(7), (0, 0)),
         ShapeError),
        (lambda: KIN.body_twist_from_wheels(np.zeros(4), [1, 2, 3, np.inf]), NonFiniteError),
        (lambda: KIN.parameters_from_twist([0.1, 0.2]), ShapeError),
        (lambda: KIN.drive_torques(np.nan, KIN.steering_angles(0, 0)), NonFiniteError),
        (lambda: KIN.wheel_rates('fast', KIN.steering_angles(0, 0)), ShapeError),
        (lambda: KIN.steering_rates(0.0, 0.0, np.nan, 0.0), NonFiniteError),
        (lambda: SteeringKinematics({'wheel_radius': 0.1}), ConfigError),
        (lambda: SteeringKinematics(GEOMETRY, icr_tolerance=0.0), ConfigError),
    ],
)
def test_bad_input_raises_named_errors(call, error):
    with pytest.raises(error) as info:
        call()
    assert str(info.value)


def test_error_messages_name_the_argument():
    with pytest.raises(ShapeError, match=r'previous: expected shape \(4,\), got \(3,\)') as info:
        KIN.steering_angles(0.0, 0.0, [0.0, 0.0, 0.0])
    assert info.value.expected == (4,) and info.value.actual == (3,)
    with pytest.raises(NonFiniteError, match='previous') as info:
        KIN.steering_angles(0.0, 0.0, [0.0, np.nan, 0.0, np.inf])
    assert info.value.indices == ((1,), (3,))


def test_all_rolling_factors_zero_is_infeasible():
    sol = KIN.steering_angles(0.0, 0.0)
    zero = type(sol)(
        angles=sol.angles, flips=sol.flips, rolling=np.zeros(4), held=sol.held,
        beta=0.0, kappa=0.0,
    )
    with pytest.raises(InfeasibleError, match='rolling factors'):
        KIN.drive_torques(1.0, zero)
