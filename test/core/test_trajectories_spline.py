"""HermiteSpline: knot interpolation, equivalence with scipy's cubic spline, validation."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.trajectories import HermiteSpline
from rover_wbc.trajectories.spline import interior_accelerations

RNG = np.random.default_rng(3)
T = np.array((0.0, 0.4, 1.5, 2.0, 3.3))
P = RNG.normal(size=(5, 2))


def test_quintic_segments_match_knot_data():
    v, a = RNG.normal(size=P.shape), RNG.normal(size=P.shape)
    s = HermiteSpline(T, P, v, a)
    for k in range(len(T) - 1):
        for t, idx in ((T[k], k), (T[k + 1] - 1e-12, k + 1)):
            val, vel, acc = s.evaluate(t)
            np.testing.assert_allclose(val, P[idx], atol=1e-9)
            np.testing.assert_allclose(vel, v[idx], atol=1e-9)
            np.testing.assert_allclose(acc, a[idx], atol=1e-8)


@pytest.mark.parametrize('bc', ['clamped', 'natural'])
def test_cubic_equals_scipy(bc):
    s = HermiteSpline.cubic(T, P, bc)
    ref = CubicSpline(T, P, axis=0, bc_type=bc if bc == 'natural' else 'clamped')
    ts = np.linspace(-0.5, 3.5, 97)
    val, vel, acc = s.evaluate_many(ts)
    tc = np.clip(ts, T[0], T[-1])
    np.testing.assert_allclose(val, ref(tc), atol=1e-12)
    np.testing.assert_allclose(vel, ref(tc, 1), atol=1e-11)
    np.testing.assert_allclose(acc, ref(tc, 2), atol=1e-10)
    for t in ts[::7]:
        one = s.evaluate(t)
        np.testing.assert_allclose(one[0], ref(np.clip(t, T[0], T[-1])), atol=1e-12)


def test_clamped_end_velocities():
    s = HermiteSpline.cubic(T, P, 'clamped', start_velocity=(1.0, 2.0), end_velocity=(3.0, 4.0))
    np.testing.assert_allclose(s.evaluate(T[0])[1], (1.0, 2.0), atol=1e-12)
    np.testing.assert_allclose(s.evaluate(T[-1])[1], (3.0, 4.0), atol=1e-12)


def test_interior_accelerations_exact_for_quadratic_velocity():
    t = np.array((0.0, 0.3, 1.0, 1.2))
    v = (2.0 * t + 1.0)[:, None]
    a = interior_accelerations(t, v)
    np.testing.assert_allclose(a[1:-1, 0], 2.0)
    assert a[0, 0] == 0.0 and a[-1, 0] == 0.0


@pytest.mark.parametrize(
    'args, match',
    [
        ((T[::-1], P, P, P), 'strictly increasing'),
        ((T, P[:3], P, P), r'values: expected shape \(5, 2\)'),
        ((T, P, P[:, :1], P), 'velocities'),
        ((T, P, P, np.full_like(P, np.nan)), 'accelerations: entry 0 at waypoint 0'),
        ((T[:1], P[:1], P[:1], P[:1]), 'at least 2'),
        ((T.reshape(5, 1), P, P, P), '1-D'),
        ((T, P[:, 0], P, P), 'values'),
    ],
)
def test_rejects_bad_knot_data(args, match):
    with pytest.raises(TrajectoryError, match=match):
        HermiteSpline(*args)


def test_cubic_rejects_bad_boundary():
    with pytest.raises(TrajectoryError, match='boundary'):
        HermiteSpline.cubic(T, P, 'not-a-knot')
    with pytest.raises(TrajectoryError, match='natural'):
        HermiteSpline.cubic(T, P, 'natural', start_velocity=(0, 0))
