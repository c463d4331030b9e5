"""Building blocks of the laws: SO(3) error, (v, β, κ) resolver, damping, platform modes."""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from scipy.linalg import eigh, expm
from scipy.spatial.transform import Rotation

from rover_wbc.controller_config import ControllerConfig
from rover_wbc.controllers import orientation_error as so3
from rover_wbc.controllers.damping import DoubleDiagonalizationDamping, ScalarDamping
from rover_wbc.controllers.kinematic_condition import (
    KinematicParameterResolver,
    PlatformReference,
    wrap_angle,
)
from rover_wbc.controllers.platform_torque_mode import PlatformTorqueMode
from rover_wbc.controllers.platform_velocity_mode import PlatformVelocityMode
from rover_wbc.controllers.wheel_ground_compensation import (
    G0,
    MomentumObserver,
    RollingResistance,
    WgcInput,
)
from rover_wbc.steering_kinematics import SteeringKinematics

LIMITS = ControllerConfig.default().limits


def skew(w):
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def left_jacobian_matrix(e):
    t = np.linalg.norm(e)
    K = skew(e)
    return np.eye(3) + (1 - math.cos(t)) / t**2 * K + (t - math.sin(t)) / t**3 * K @ K


# ---------------------------------------------------------------- SO(3) error

@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-3.1, 3.1), min_size=3, max_size=3))
def test_rotation_vector_matches_scipy(r):
    r = np.array(r)
    if np.linalg.norm(r) > 3.1:
        r *= 3.1 / np.linalg.norm(r)
    R = Rotation.from_rotvec(r).as_matrix()
    assert np.allclose(so3.rotation_vector(R), r, atol=1e-8)


def test_rotation_vector_near_pi_and_identity():
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    for t in (math.pi, math.pi - 1e-7, 1e-9, 0.0):
        R = Rotation.from_rotvec(t * axis).as_matrix()
        e = np.array(so3.rotation_vector(R))
        assert np.allclose(Rotation.from_rotvec(e).as_matrix(), R, atol=1e-7)
        assert np.linalg.norm(e) == pytest.approx(t, abs=1e-7)


@pytest.mark.parametrize('seed', range(5))
def test_left_jacobian_products_and_derivative(seed):
    rng = np.random.default_rng(seed)
    e = rng.normal(size=3)
    e *= rng.uniform(1e-5, 3.0) / np.linalg.norm(e)
    x, ed = rng.normal(size=3), rng.normal(size=3)
    Jl = left_jacobian_matrix(e)
    assert np.allclose(so3.left_jacobian_times(e, x), Jl @ x)
    assert np.allclose(so3.left_jacobian_inverse_times(e, x), np.linalg.solve(Jl, x))
    assert np.allclose(so3.left_jacobian_inverse_transpose_times(e, x),
                       np.linalg.solve(Jl.T, x))
    h = 1e-6
    fd = (left_jacobian_matrix(e + h * ed) - left_jacobian_matrix(e - h * ed)) @ x / (2 * h)
    assert np.allclose(so3.left_jacobian_dot_times(e, ed, x), fd, atol=1e-7)
    # Defining property: d/dt exp([e]) exp([e])ᵀ = [J_l(e) ė].
    W = (expm(skew(e + h * ed)) - expm(skew(e - h * ed))) / (2 * h) @ expm(skew(e)).T
    assert np.allclose([W[2, 1], W[0, 2], W[1, 0]], Jl @ ed, atol=1e-7)


# ---------------------------------------------------------------- resolver (eq. 59-61)

@settings(max_examples=60, deadline=None)
@given(
    st.floats(0.05, 0.45), st.floats(-math.pi, math.pi), st.floats(-0.5, 0.5),
    st.floats(-math.pi, math.pi),
)
def test_exact_solution_reproduces_the_wanted_twist(speed, direction, wt, beta_prev):
    res = KinematicParameterResolver(LIMITS, beta=beta_prev)
    w = (speed * math.cos(direction), speed * math.sin(direction), wt)
    ref = res.resolve(w, (0.0, 0.0, 0.0), dt=10.0)  # long dt: no rate limit
    sigma = np.array([math.cos(ref.beta), math.sin(ref.beta), ref.kappa])
    if not ref.saturated_kappa:
        assert np.allclose(sigma * ref.v, w, atol=1e-12)
    assert abs(wrap_angle(ref.beta - beta_prev)) <= 0.5 * math.pi + 0.2  # sign choice
    assert abs(ref.v) == pytest.approx(speed)


def test_derivatives_match_finite_differences_of_the_solution():
    res = KinematicParameterResolver(LIMITS)

    def w_of(t):
        return np.array([0.2 + 0.05 * t, 0.1 * math.sin(t), 0.1 * math.cos(2 * t)])

    def wd_of(t):
        return np.array([0.05, 0.1 * math.cos(t), -0.2 * math.sin(2 * t)])

    h = 1e-5
    out = []
    for t in (0.5 - h, 0.5, 0.5 + h):
        out.append(res.resolve(w_of(t), wd_of(t), dt=1.0))
    assert out[1].exact
    for name, dname in (('v', 'v_dot'), ('beta', 'beta_dot'), ('kappa', 'kappa_dot')):
        fd = (getattr(out[2], name) - getattr(out[0], name)) / (2 * h)
        assert getattr(out[1], dname) == pytest.approx(fd, rel=1e-5, abs=1e-8)


def test_reversal_drives_backwards_and_keeps_beta():
    res = KinematicParameterResolver(LIMITS, beta=0.3)
    fwd = res.resolve((0.2 * math.cos(0.3), 0.2 * math.sin(0.3), 0.0), (0, 0, 0), 1.0)
    back = res.resolve((-0.2 * math.cos(0.3), -0.2 * math.sin(0.3), 0.0), (0, 0, 0), 1.0)
    assert fwd.v == pytest.approx(0.2) and back.v == pytest.approx(-0.2)
    assert back.beta == pytest.approx(fwd.beta)


def test_v_to_zero_policy_holds_direction_and_stays_finite():
    res = KinematicParameterResolver(LIMITS, beta=0.7, kappa=0.2)
    for w in ((0.0, 0.0, 0.0), (1e-12, -1e-12, 0.3), (0.0, 0.0, 1e3)):
        ref = res.resolve(w, (1.0, 1.0, 1.0), dt=1e-3)
        assert ref.singular and ref.beta == pytest.approx(0.7)
        assert all(math.isfinite(x) for x in ref[:6])
        assert abs(ref.kappa) <= LIMITS.kappa_max + 1e-12
        assert abs(ref.v) < LIMITS.v_eps


def test_limits_and_rate_limits():
    res = KinematicParameterResolver(LIMITS)
    ref = res.resolve((0.0, 5.0, 0.0), (0, 0, 0), dt=1e-3)  # wants β = π/2 at 5 m/s
    assert ref.saturated_rate and ref.beta == pytest.approx(LIMITS.beta_rate_max * 1e-3)
    assert ref.beta_dot == LIMITS.beta_rate_max
    assert abs(ref.v) <= LIMITS.v_ref_max
    res = KinematicParameterResolver(LIMITS)
    ref = res.resolve((2.0, 0.0, 0.0), (0, 0, 0), dt=1.0)
    assert ref.saturated_v and ref.v == LIMITS.v_ref_max and ref.v_dot == 0.0
    ref = res.resolve((0.1, 0.0, 1.0), (0, 0, 0), dt=10.0)  # κ = 10 > κ_max
    assert ref.saturated_kappa and ref.kappa == LIMITS.kappa_max


def test_no_sign_flip_flop_near_perpendicular_twist():
    res = KinematicParameterResolver(LIMITS, beta=0.0)
    res.resolve((0.2, 0.0, 0.0), (0, 0, 0), dt=1.0)
    betas = []
    for k in range(200):
        a = 0.5 * math.pi + 0.05 * (-1) ** k  # w oscillates around perpendicular
        betas.append(res.resolve((0.2 * math.cos(a), 0.2 * math.sin(a), 0.0), (0, 0, 0),
                                 dt=1e-3).beta)
    jumps = np.abs(np.diff(betas))
    assert jumps.max() <= LIMITS.beta_rate_max * 1e-3 + 1e-12


# ---------------------------------------------------------------- damping

def spd(rng, n, scale=1.0):
    A = rng.normal(size=(n, n))
    return scale * (A @ A.T + n * np.eye(n))


def test_double_diagonalization_gives_each_mode_its_damping_ratio(rng):
    cfg = ControllerConfig.default().with_parameters(
        {'damping.floor_platform': 0.0, 'damping.floor_arm': 0.0}).damping
    dd = DoubleDiagonalizationDamping(cfg)
    M = spd(rng, 7)
    k_v = rng.uniform(10, 1000, 7)
    H = dd.joint_space(M, k_v, 0.7)
    lam, phi = eigh(np.diag(k_v), M)  # φᵀMφ = I, φᵀKφ = diag(λ)
    assert np.allclose(phi.T @ H @ phi, np.diag(2 * 0.7 * np.sqrt(lam)), atol=1e-8)
    J_t = rng.normal(size=(6, 7))
    k_x = rng.uniform(10, 1000, 6)
    H = dd.task_space(M, J_t, k_x, np.full(6, 0.7), (6,), np.array([50.0]), 0.7)
    K = J_t.T @ np.diag(k_x) @ J_t
    K[6, 6] += 50.0
    lam, phi = eigh(K, M)
    assert np.allclose(phi.T @ H @ phi, np.diag(2 * 0.7 * np.sqrt(lam)), atol=1e-8)
    assert np.linalg.eigvalsh(H).min() > 0


def test_scalar_damping_is_the_exp1_rule(rng):
    cfg = ControllerConfig.default().with_parameters(
        {'damping.floor_platform': 0.0, 'damping.floor_arm': 0.0}).damping
    H = ScalarDamping(cfg).joint_space(spd(rng, 7), np.array([1500.0] + [40.0] * 6), 0.5)
    assert H[0, 0] == pytest.approx(2 * 0.5 * math.sqrt(1500.0 * 42.0))
    assert np.count_nonzero(H - np.diag(np.diag(H))) == 0


# ---------------------------------------------------------------- platform modes

def test_torque_mode_split_reproduces_tau_v_and_saturates(geometry):
    sk = SteeringKinematics(geometry)
    mode = PlatformTorqueMode(sk, LIMITS)
    ref = PlatformReference(0.2, 0.3, 0.4, 0.0, 0.1, 0.0)
    tau = np.array([25.0, 1.0, -2.0, 3.0, 0.5, -0.5, 100.0])
    out = mode.command(tau, ref)
    sol = sk.steering_angles(0.3, 0.4)
    assert np.allclose(out.command.steering_angles, sol.angles)
    assert out.tau_v_applied == pytest.approx(25.0)
    assert float(out.command.wheel_torques @ sol.rolling) / sk.wheel_radius == pytest.approx(25.0)
    assert out.command.arm_torques[5] == LIMITS.arm_torque_max[5] and out.torque_saturated
    big = mode.command(np.array([5000.0, 0, 0, 0, 0, 0, 0]), ref)
    assert np.abs(big.command.wheel_torques).max() == pytest.approx(
        min(LIMITS.drive_torque_max, geometry.drive_torque_limit))
    assert big.torque_saturated


def test_velocity_mode_wheel_rates_and_steering_rate_bound(geometry):
    sk = SteeringKinematics(geometry)
    mode = PlatformVelocityMode(sk, LIMITS)
    ref = PlatformReference(0.3, -0.2, 0.5, 0.0, 50.0, 0.0)  # absurd β̇
    out = mode.command(np.zeros(7), ref)
    sol = sk.steering_angles(-0.2, 0.5)
    assert np.allclose(out.command.wheel_rates, sol.rolling * 0.3 / sk.wheel_radius)
    assert np.all(out.command.wheel_torques == 0.0)
    assert out.steering_rate_saturated
    assert np.abs(out.command.steering_rates).max() <= geometry.steering_rate_limit + 1e-12


# ---------------------------------------------------------------- τ_wgc models

def test_rolling_resistance_opposes_v_ref():
    cfg = ControllerConfig.default().wgc
    rr = RollingResistance(cfg, mass=60.0)
    f = rr.force(WgcInput(1e-3, 0.0, 0.3, 0, 0, 0, True))
    assert f == pytest.approx(-cfg.c_rr * 60.0 * G0, rel=1e-6)
    assert rr.force(WgcInput(1e-3, 0.0, -0.3, 0, 0, 0, True)) == pytest.approx(-f)


def test_momentum_observer_tracks_a_constant_force_on_a_point_mass():
    """Point mass m v̇ = τ + f: the residual converges to f at rate K_o."""
    obs = MomentumObserver(gain=20.0, limit=500.0)
    m, v, f, dt = 50.0, 0.0, -35.0, 1e-3
    for k in range(1000):
        tau = 10.0 * math.sin(0.01 * k)
        inp = WgcInput(dt, v, 0.0, m * v, 0.0, 0.0, True)
        est = obs.force(inp)
        obs.record(inp, tau)
        v += dt * (tau + f) / m
    assert est == pytest.approx(f, rel=1e-3)
    assert obs.force(WgcInput(dt, v, 0.0, m * v, 0.0, 0.0, False)) == 0.0  # velocity mode


def test_fast_steering_path_equals_steering_kinematics(geometry):
    """The per-cycle steering code of the platform interfaces follows SteeringKinematics."""
    sk = SteeringKinematics(geometry)
    mode = PlatformVelocityMode(sk, ControllerConfig.default().with_parameters(
        {'limits.steering_rate_max': 100.0}).limits)
    rng = np.random.default_rng(7)
    prev = None
    for _ in range(300):
        beta, kappa = rng.uniform(-math.pi, math.pi), rng.uniform(-3.0, 3.0)
        bd, kd = rng.normal(), rng.normal()
        if rng.random() < 0.3:  # continue near the previous configuration (hysteresis)
            beta, kappa = beta * 0.01, kappa * 0.01
        mode.previous_angles = prev
        angles, rolling, rates, _ = mode.steer(PlatformReference(0.1, beta, kappa, 0.0, bd, kd))
        sol = sk.steering_angles(beta, kappa, prev)
        assert np.allclose(angles, sol.angles, atol=1e-12)
        assert np.allclose(rolling, sol.rolling, atol=1e-12)
        ref_rates = np.clip(sk.steering_rates(beta, kappa, bd, kd, sol),
                            -geometry.steering_rate_limit, geometry.steering_rate_limit)
        assert np.allclose(rates, ref_rates, atol=1e-9)
        prev = sol.angles
