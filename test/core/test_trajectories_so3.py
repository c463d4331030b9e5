"""SO(3) helpers of rover_wbc.trajectories.so3 against definitions and finite differences."""

import math

import numpy as np
import pytest

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.trajectories import so3

RNG = np.random.default_rng(1234)
# Angles from tiny (Taylor branch) through the branch switch to near pi.
ANGLES = (0.0, 1e-7, 1e-3, 0.05, 0.0999, 0.1001, 0.7, 2.0, 3.0, math.pi - 1e-4)


def random_axis():
    v = RNG.normal(size=3)
    return v / np.linalg.norm(v)


def dexp_fd(r, r_dot, h=1e-6):
    """Angular velocity of exp(r(t)) in the outer frame by central differences."""
    Rp = so3.exp3(r + h * r_dot)
    Rm = so3.exp3(r - h * r_dot)
    return so3.log3(Rp @ Rm.T) / (2 * h)


@pytest.mark.parametrize('angle', ANGLES)
def test_exp_is_rotation_and_log_inverts_it(angle):
    r = random_axis() * angle
    R = so3.exp3(r)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(so3.log3(R), r, atol=1e-10)


def test_exp_matches_matrix_exponential():
    from scipy.linalg import expm

    for _ in range(5):
        r = RNG.normal(size=3)
        np.testing.assert_allclose(so3.exp3(r), expm(so3.skew(r)), atol=1e-13)


def test_log_at_pi_returns_angle_pi():
    for _ in range(5):
        n = random_axis()
        r = so3.log3(so3.exp3(n * math.pi))
        assert np.linalg.norm(r) == pytest.approx(math.pi, abs=1e-9)
        np.testing.assert_allclose(so3.exp3(r), so3.exp3(n * math.pi), atol=1e-12)


@pytest.mark.parametrize('angle', ANGLES[1:])
def test_left_jacobian_maps_rotvec_rate_to_angular_velocity(angle):
    r = random_axis() * angle
    r_dot = RNG.normal(size=3)
    np.testing.assert_allclose(so3.left_jacobian(r) @ r_dot, dexp_fd(r, r_dot), atol=1e-7)
    Jinv = so3.left_jacobian_inverse(r)
    np.testing.assert_allclose(Jinv @ so3.left_jacobian(r), np.eye(3), atol=1e-12)


@pytest.mark.parametrize('angle', ANGLES[1:])
def test_left_jacobian_derivative_against_finite_differences(angle):
    r = random_axis() * angle
    r_dot = RNG.normal(size=3)
    h = 1e-6
    fd = (so3.left_jacobian(r + h * r_dot) - so3.left_jacobian(r - h * r_dot)) / (2 * h) @ r_dot
    np.testing.assert_allclose(so3.left_jacobian_dot_times(r, r_dot), fd, atol=1e-8)


@pytest.mark.parametrize('angle', (0.0, 1e-4, 0.08, 0.5, 2.5))
def test_rate_to_angular_against_finite_differences_of_rotation(angle):
    """Check omega and alpha of R(t) = R0 exp(r(t)) for a curved r(t) against R(t) itself."""
    R0 = so3.exp3(RNG.normal(size=3))
    r0 = random_axis() * angle
    r1, r2 = RNG.normal(size=3), RNG.normal(size=3)

    def r_of(t):
        return r0 + r1 * t + 0.5 * r2 * t * t

    h = 1e-5
    R, omega, alpha = so3.rate_to_angular(R0, r_of(0.0), r1, r2)
    np.testing.assert_allclose(R, R0 @ so3.exp3(r0), atol=1e-14)
    Rp, Rm = R0 @ so3.exp3(r_of(h)), R0 @ so3.exp3(r_of(-h))
    np.testing.assert_allclose(omega, so3.log3(Rp @ Rm.T) / (2 * h), atol=1e-8)
    _, wp, _ = so3.rate_to_angular(R0, r_of(h), r1 + r2 * h, r2)
    _, wm, _ = so3.rate_to_angular(R0, r_of(-h), r1 - r2 * h, r2)
    np.testing.assert_allclose(alpha, (wp - wm) / (2 * h), atol=1e-7)
    # The inverse map gives the rates back.
    rd, rdd = so3.angular_to_rate(R0, r_of(0.0), omega, alpha)
    np.testing.assert_allclose(rd, r1, atol=1e-12)
    np.testing.assert_allclose(rdd, r2, atol=1e-11)


def test_vectorised_rates_match_scalar_version():
    r = np.vstack([random_axis() * a for a in ANGLES])
    rd = RNG.normal(size=r.shape)
    rdd = RNG.normal(size=r.shape)
    w, al = so3.rates_to_angular_many(r, rd, rdd)
    for i in range(r.shape[0]):
        _, wi, ali = so3.rate_to_angular(np.eye(3), r[i], rd[i], rdd[i])
        np.testing.assert_allclose(w[i], wi, atol=1e-13)
        np.testing.assert_allclose(al[i], ali, atol=1e-12)


def test_left_jacobian_inverse_singular_at_two_pi():
    with pytest.raises(TrajectoryError, match='singularity'):
        so3.left_jacobian_inverse(np.array((2 * math.pi, 0.0, 0.0)))


def test_nearest_equivalent_unwraps_across_pi():
    axis = random_axis()
    prev = axis * 3.0
    r = so3.log3(so3.exp3(axis * 3.4))  # wrapped to about -2.88 along axis
    out = so3.nearest_equivalent(r, prev)
    np.testing.assert_allclose(out, axis * 3.4, atol=1e-9)
    np.testing.assert_allclose(so3.exp3(out), so3.exp3(r), atol=1e-12)
    np.testing.assert_allclose(so3.nearest_equivalent(np.zeros(3), axis * 6.2),
                               axis * 2 * math.pi, atol=1e-12)


def test_quaternion_round_trip_and_convention():
    # 90 deg about z: (x, y, z, w) = (0, 0, sin 45, cos 45).
    R = so3.quaternion_xyzw_to_matrix([0, 0, math.sqrt(0.5), math.sqrt(0.5)])
    np.testing.assert_allclose(R, so3.rotation_about_z(math.pi / 2), atol=1e-15)
    for _ in range(5):
        R = so3.exp3(RNG.normal(size=3))
        q = so3.matrix_to_quaternion_xyzw(R)
        np.testing.assert_allclose(so3.quaternion_xyzw_to_matrix(q), R, atol=1e-12)


@pytest.mark.parametrize(
    'q, match',
    [([0, 0, 0], 'expected 4 numbers'), ([0, 0, 0, 2], 'norm'), ([0, 0, np.nan, 1], 'non-finite')],
)
def test_quaternion_bad_input(q, match):
    with pytest.raises(TrajectoryError, match=match):
        so3.quaternion_xyzw_to_matrix(q)


@pytest.mark.parametrize(
    'R, match',
    [
        (np.eye(3) * 1.01, 'not orthonormal'),
        (np.diag((1.0, 1.0, -1.0)), 'determinant'),
        (np.eye(4), '3x3'),
        (np.full((3, 3), np.inf), 'non-finite'),
    ],
)
def test_check_rotation_rejects(R, match):
    with pytest.raises(TrajectoryError, match=match):
        so3.check_rotation('R', R)


def test_vectorised_inverse_map_matches_scalar_version():
    R0 = so3.exp3(RNG.normal(size=3))
    r = np.vstack([random_axis() * a for a in ANGLES])
    w = RNG.normal(size=r.shape)
    al = RNG.normal(size=r.shape)
    rd, rdd = so3.angular_to_rates_many(R0, r, w, al)
    for i in range(r.shape[0]):
        rdi, rddi = so3.angular_to_rate(R0, r[i], w[i], al[i])
        np.testing.assert_allclose(rd[i], rdi, atol=1e-12)
        np.testing.assert_allclose(rdd[i], rddi, atol=1e-11)
    np.testing.assert_allclose(so3.left_jacobian_inverse_many(r)[3],
                               so3.left_jacobian_inverse(r[3]), atol=1e-14)
    with pytest.raises(TrajectoryError, match='rotation vector 1 .* singularity'):
        so3.left_jacobian_inverse_many(np.array(((0.1, 0, 0), (0, 0, 4 * math.pi))))
