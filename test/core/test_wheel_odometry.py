"""Tests of the wheel odometry."""

import math

import numpy as np
import pytest

from rover_wbc.description import RoverGeometry
from rover_wbc.exceptions import ConfigError, NonFiniteError, ShapeError
from rover_wbc.steering_kinematics import SteeringKinematics
from rover_wbc.wheel_odometry import WheelOdometry, arc_displacement

KIN = SteeringKinematics(RoverGeometry())


def _drive(odom, beta, kappa, v, duration, dt, t0=0.0):
    sol = KIN.steering_angles(beta, kappa)
    rates = KIN.wheel_rates(v, sol)
    n = int(round(duration / dt))
    est = odom.update(t0, sol.angles, rates)
    for k in range(1, n + 1):
        est = odom.update(t0 + k * dt, sol.angles, rates)
    return est


@pytest.mark.parametrize(
    ('beta', 'kappa', 'v'),
    [(0.0, 0.8, 0.3), (0.6, -1.5, 0.2), (-2.0, 0.4, -0.25), (1.2, 2.5, 0.1)],
)
def test_constant_curvature_arc_is_integrated_exactly(beta, kappa, v):
    pose0 = np.array([1.0, -2.0, 0.7])
    odom = WheelOdometry(KIN)
    odom.reset(pose0)
    duration = 7.3
    est = _drive(odom, beta, kappa, v, duration, dt=0.01)
    # Independent geometry: the platform point circles its ICR at radius 1/|κ|.
    heading0 = pose0[2] + beta
    icr = pose0[:2] + np.array([-math.sin(heading0), math.cos(heading0)]) / kappa
    x, y, theta = est.pose_odom
    assert theta == pytest.approx(pose0[2] + kappa * v * duration, abs=1e-9)
    assert math.hypot(x - icr[0], y - icr[1]) == pytest.approx(1 / abs(kappa), abs=1e-9)
    swept = math.atan2(y - icr[1], x - icr[0]) - math.atan2(pose0[1] - icr[1], pose0[0] - icr[0])
    expected = kappa * v * duration
    assert math.remainder(swept - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
    assert est.distance == pytest.approx(abs(v) * duration, rel=1e-9)
    np.testing.assert_allclose(est.twist_body, KIN.sigma_body(beta, kappa) * v, atol=1e-12)


def test_step_size_does_not_matter_for_a_constant_twist():
    results = []
    for dt in (0.001, 0.1, 2.5):
        odom = WheelOdometry(KIN)
        results.append(_drive(odom, 0.3, 1.1, 0.2, 5.0, dt).pose_odom)
    np.testing.assert_allclose(results[0], results[1], atol=1e-10)
    np.testing.assert_allclose(results[0], results[2], atol=1e-10)


def test_straight_line_and_small_rotation_branch():
    odom = WheelOdometry(KIN)
    est = _drive(odom, 0.5, 0.0, 0.2, 5.0, 0.01)
    np.testing.assert_allclose(est.pose_odom, [math.cos(0.5), math.sin(0.5), 0.0], atol=1e-12)
    # The series branch (|ω dt| < 1e-4) and the closed form agree at the switch.
    for w in (0.99e-4, 1.01e-4):
        twist = np.array([0.3, -0.1, w])
        exact = np.array([
            (math.sin(w) * 0.3 - (1 - math.cos(w)) * -0.1) / w,
            ((1 - math.cos(w)) * 0.3 + math.sin(w) * -0.1) / w,
            w,
        ])
        np.testing.assert_allclose(arc_displacement(twist, 1.0), exact, atol=1e-15)


def test_covariance_grows_with_distance():
    odom = WheelOdometry(KIN)
    est0 = odom.estimate
    np.testing.assert_array_equal(est0.pose_covariance, 0.0)
    est1 = _drive(odom, 0.0, 0.0, 0.2, 5.0, 0.01)  # 1 m straight
    cov1 = est1.pose_covariance
    np.testing.assert_allclose(cov1, cov1.T)
    assert np.linalg.eigvalsh(cov1).min() >= -1e-15
    assert math.sqrt(cov1[0, 0]) == pytest.approx(0.02, rel=1e-6)  # sqrt(k_trans · 1 m)
    assert cov1[1, 1] > cov1[0, 0]  # heading uncertainty adds lateral error
    est2 = _drive(odom, 0.0, 0.0, 0.2, 5.0, 0.01, t0=5.0)
    assert np.trace(est2.pose_covariance) > np.trace(cov1)
    # Standing still adds nothing.
    est3 = _drive(odom, 0.0, 0.0, 0.0, 3.0, 0.01, t0=10.0)
    np.testing.assert_allclose(est3.pose_covariance, est2.pose_covariance)


def test_twist_covariance_reflects_inconsistent_wheels(rng):
    sol = KIN.steering_angles(0.2, 0.5)
    rates = np.array(KIN.wheel_rates(0.3, sol))
    clean = WheelOdometry(KIN).update(0.0, sol.angles, rates).twist_covariance
    noisy_rates = rates + rng.normal(0, 0.5, 4)
    noisy = WheelOdometry(KIN).update(0.0, sol.angles, noisy_rates).twist_covariance
    assert np.trace(noisy) > 10 * np.trace(clean)


def test_reset_and_time_base():
    odom = WheelOdometry(KIN)
    odom.reset((3.0, 4.0, -1.0), covariance=np.eye(3) * 0.01, stamp=2.0)
    est = odom.estimate
    np.testing.assert_array_equal(est.pose_odom, [3.0, 4.0, -1.0])
    np.testing.assert_array_equal(est.pose_covariance, np.eye(3) * 0.01)
    assert est.stamp == 2.0 and est.distance == 0.0
    sol = KIN.steering_angles(0.0, 0.0)
    est = odom.update(3.0, sol.angles, KIN.wheel_rates(0.1, sol))
    assert est.pose_odom[0] == pytest.approx(3.0 + 0.1 * math.cos(-1.0))
    with pytest.raises(ConfigError, match='backwards'):
        odom.update(2.5, sol.angles, KIN.wheel_rates(0.1, sol))
    with pytest.raises(ValueError):
        est.pose_odom[0] = 0.0  # read-only


def test_integrate_twist_matches_wheel_update():
    a, b = WheelOdometry(KIN), WheelOdometry(KIN)
    sol = KIN.steering_angles(-0.4, 0.9)
    rates = KIN.wheel_rates(0.25, sol)
    twist = KIN.sigma_body(-0.4, 0.9) * 0.25
    for k in range(50):
        ea = a.update(0.02 * k, sol.angles, rates)
        eb = b.integrate_twist(0.02 * k, twist)
    np.testing.assert_allclose(ea.pose_odom, eb.pose_odom, atol=1e-12)


def test_heading_is_not_wrapped():
    odom = WheelOdometry(KIN)
    est = _drive(odom, 0.0, 2.0, 0.5, 10.0, 0.01)  # 10 rad of heading change
    assert est.pose_odom[2] == pytest.approx(10.0, abs=1e-9)


@pytest.mark.parametrize(
    ('call', 'error'),
    [
        (lambda o: o.update(0.0, [0, 0, 0], [0, 0, 0, 0]), ShapeError),
        (lambda o: o.update(0.0, [0, 0, 0, 0], [0, np.nan, 0, 0]), NonFiniteError),
        (lambda o: o.update(np.inf, [0, 0, 0, 0], [0, 0, 0, 0]), NonFiniteError),
        (lambda o: o.reset((0.0, 0.0)), ShapeError),
        (lambda o: o.reset((0, 0, 0), covariance=[[1, 2, 0], [0, 1, 0], [0, 0, 1]]), ConfigError),
        (lambda o: o.integrate_twist(0.0, [0.1, np.nan, 0.0]), NonFiniteError),
        (lambda o: WheelOdometry(RoverGeometry()), ConfigError),
        (lambda o: WheelOdometry(KIN, k_trans=-1.0), ConfigError),
    ],
)
def test_bad_input_raises_named_errors(call, error):
    with pytest.raises(error):
        call(WheelOdometry(KIN))


def _reference_odometry(pose0, cov0, samples):
    """Run the odometry in matrix form: fit_body_twist, inv(MᵀM), F P Fᵀ + G Q Gᵀ."""
    k_trans, k_rot, k_yaw, floor2 = 4e-4, 1e-4, 1e-3, 0.005**2
    pose, cov = np.array(pose0, dtype=float), np.array(cov0, dtype=float)
    out, t_prev = [], None
    for t, phi, w in samples:
        fit = KIN.fit_body_twist(phi, w)
        sigma2 = max(float(fit.residual @ fit.residual) / 5, floor2)
        twist_cov = sigma2 * np.linalg.inv(fit.normal_matrix)
        twist = fit.twist_body
        if t_prev is not None:
            d = arc_displacement(twist, t - t_prev)
            c, s = math.cos(pose[2]), math.sin(pose[2])
            G = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            dxy = G[:2, :2] @ d[:2]
            F = np.array([[1.0, 0.0, -dxy[1]], [0.0, 1.0, dxy[0]], [0.0, 0.0, 1.0]])
            ds = math.hypot(twist[0], twist[1]) * (t - t_prev)
            Q = np.diag([k_trans * ds, k_trans * ds, k_rot * ds + k_yaw * abs(d[2])])
            cov = F @ cov @ F.T + G @ Q @ G.T
            pose = pose + np.array([dxy[0], dxy[1], d[2]])
        t_prev = t
        out.append((pose.copy(), twist, cov.copy(), twist_cov))
    return out


def test_fast_update_equals_the_matrix_form(rng):
    """update() (plain floats, constant normal matrix) = fit_body_twist and the matrix update."""
    pose0, cov0 = (0.3, -0.2, 1.0), np.diag([0.01, 0.02, 0.03])
    odom = WheelOdometry(KIN)
    odom.reset(pose0, cov0)
    samples = [(k * 1e-3 + (0.05 if k > 150 else 0.0), rng.uniform(-2.5, 2.5, 4),
                rng.normal(0.0, 3.0, 4)) for k in range(300)]
    expected = _reference_odometry(pose0, cov0, samples)
    for (t, phi, w), (pose, twist, cov, twist_cov) in zip(samples, expected, strict=True):
        est = odom.update(t, list(phi) if t > 0.2 else phi, w)
        np.testing.assert_allclose(est.pose_odom, pose, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(est.twist_body, twist, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(est.pose_covariance, cov, rtol=1e-11, atol=1e-16)
        np.testing.assert_allclose(est.twist_covariance, twist_cov, rtol=1e-11, atol=1e-16)
        np.testing.assert_array_equal(est.pose_covariance, est.pose_covariance.T)
        assert not est.pose_odom.flags.writeable and not est.twist_covariance.flags.writeable


def test_subclassed_fit_takes_the_general_path(rng):
    """A kinematics subclass that redefines fit_body_twist is called; results match."""
    calls = []

    class Counting(SteeringKinematics):
        def fit_body_twist(self, angles, wheel_rates):
            calls.append(1)
            return super().fit_body_twist(angles, wheel_rates)

    fast, general = WheelOdometry(KIN), WheelOdometry(Counting(RoverGeometry()))
    for k in range(20):
        phi, w = rng.uniform(-1.0, 1.0, 4), rng.normal(0.0, 2.0, 4)
        a, b = fast.update(0.01 * k, phi, w), general.update(0.01 * k, phi, w)
        np.testing.assert_allclose(a.pose_odom, b.pose_odom, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(a.twist_covariance, b.twist_covariance, rtol=1e-11,
                                   atol=1e-16)
    assert len(calls) == 20
