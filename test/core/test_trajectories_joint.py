"""JointTrajectory over q = (x, y, θ, η1..η6)."""

import math

import numpy as np
import pytest

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.names import GENERALIZED_COORDS
from rover_wbc.trajectories import JointReference, JointTrajectory, minimum_jerk_joint

RNG = np.random.default_rng(11)


def waypoints(n=6):
    times = np.concatenate(((0.0,), np.cumsum(RNG.uniform(0.5, 1.5, n - 1))))
    q = np.cumsum(RNG.normal(size=(n, 9)) * 0.4, axis=0)
    return times, q


def kinds():
    t, q = waypoints()
    v = RNG.normal(size=q.shape) * 0.2
    return {
        'cubic': JointTrajectory(t, q),
        'natural': JointTrajectory(t, q, boundary='natural'),
        'quintic': JointTrajectory(t, q, velocities=v, accelerations=v * 0.5),
        'quintic_estimated': JointTrajectory(t, q, velocities=v),
    }


@pytest.mark.parametrize('kind', list(kinds()))
def test_derivatives_match_finite_differences_and_c2_at_knots(kind):
    traj = kinds()[kind]
    h = 1e-5
    for t in np.linspace(traj.start_time + 1e-3, traj.end_time - 1e-3, 30):
        a, b, c = traj.sample(t - h), traj.sample(t + h), traj.sample(t)
        np.testing.assert_allclose(c.q_dot, (b.q - a.q) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(c.q_ddot, (b.q_dot - a.q_dot) / (2 * h), atol=1e-6)
    for t in traj.times[1:-1]:
        a, b = traj.sample(t - 1e-9), traj.sample(t + 1e-9)
        np.testing.assert_allclose(a.q, b.q, atol=1e-7)
        np.testing.assert_allclose(a.q_dot, b.q_dot, atol=1e-6)
        np.testing.assert_allclose(a.q_ddot, b.q_ddot, atol=1e-6)


def test_interpolates_waypoints_and_stops_exactly():
    t, q = waypoints()
    traj = JointTrajectory(t, q, unwrap=False)
    for k in range(len(t) - 1):
        np.testing.assert_allclose(traj.sample(t[k]).q, q[k], atol=1e-12)
    end = traj.sample(t[-1] + 3.0)
    assert end.stopped
    assert np.array_equal(end.q_dot, np.zeros(9)) and np.array_equal(end.q_ddot, np.zeros(9))
    np.testing.assert_allclose(end.q, q[-1], atol=1e-12)
    before = traj.sample(t[0] - 1.0)
    assert not before.stopped and np.array_equal(before.q_dot, np.zeros(9))
    np.testing.assert_allclose(before.q, q[0], atol=1e-12)


def test_names_reorder_columns():
    t, q = waypoints(3)
    names = list(reversed(GENERALIZED_COORDS))
    traj = JointTrajectory(t, q[:, ::-1], names=names, unwrap=False)
    np.testing.assert_allclose(traj.sample(t[1]).q, q[1], atol=1e-12)


def test_unwrap_takes_shortest_way_for_theta_and_continuous_joints_only():
    q0 = np.zeros(9)
    q1 = np.zeros(9)
    q0[2], q1[2] = 3.0, -3.0  # θ: shortest way is +0.28 rad through pi
    q0[3], q1[3] = 3.0, -3.0  # joint 1 (continuous): unwrapped too
    q0[4], q1[4] = 4.0, 1.0  # joint 2 (limited range): taken literally
    traj = JointTrajectory((0.0, 1.0), (q0, q1))
    end = traj.sample(1.0).q
    assert end[2] == pytest.approx(2 * math.pi - 3.0)
    assert end[3] == pytest.approx(2 * math.pi - 3.0)
    assert end[4] == pytest.approx(1.0)
    literal = JointTrajectory((0.0, 1.0), (q0, q1), unwrap=False)
    assert literal.sample(1.0).q[2] == pytest.approx(-3.0)


def test_starting_from_has_no_jump_and_unwraps_to_reference():
    t, q = waypoints()
    old = JointTrajectory(t, q)
    ts = 0.5 * (t[2] + t[3])
    ref = old.sample(ts)
    t2, q2 = waypoints()
    q2[:, 2] += 4 * math.pi  # same headings, two turns away
    new = JointTrajectory(t2, q2, unwrap=False).shifted(ts).starting_from(ref)
    at = new.sample(ts)
    np.testing.assert_allclose(at.q, ref.q, atol=1e-12)
    np.testing.assert_allclose(at.q_dot, ref.q_dot, atol=1e-12)
    np.testing.assert_allclose(at.q_ddot, ref.q_ddot, atol=1e-12)
    # The first kept waypoint's heading moved by a multiple of 2 pi to within pi of the reference.
    theta_1 = new.waypoints()[1].q[2]
    turns = (theta_1 - q2[1, 2]) / (2 * math.pi)
    assert turns == pytest.approx(round(turns), abs=1e-12)
    assert abs(theta_1 - ref.q[2]) <= math.pi
    with pytest.raises(TrajectoryError, match='expected a JointReference'):
        new.starting_from(None)


def test_check_limits():
    q1 = np.zeros(9)
    q1[:3] = (3.0, 4.0, 1.0)
    q1[8] = 2.0
    traj = minimum_jerk_joint(np.zeros(9), q1, 10.0)
    traj.check_limits(v_max=1.875 * 5 / 10, omega_max=0.1875 + 1e-12)
    with pytest.raises(TrajectoryError, match=r'platform speed 0.\d+ m/s at t=\d.\d+ s exceeds '
                                              'v_max=0.5'):
        traj.check_limits(v_max=0.5, omega_max=1.0)
    with pytest.raises(TrajectoryError, match='platform yaw rate .* omega_max=0.1'):
        traj.check_limits(v_max=1.0, omega_max=0.1)
    with pytest.raises(TrajectoryError, match=r'joint 6 speed .* joint_velocity_max\[5\]'):
        traj.check_limits(v_max=1.0, omega_max=1.0, joint_velocity_max=[1, 1, 1, 1, 1, 0.3])
    with pytest.raises(TrajectoryError, match='platform acceleration'):
        traj.check_limits(v_max=1.0, omega_max=1.0, a_max=0.1)
    with pytest.raises(TrajectoryError, match='joint_velocity_max: expected 6'):
        traj.check_limits(v_max=1.0, omega_max=1.0, joint_velocity_max=[1, 1])


BAD = [
    ({'times': (0.0, 0.0)}, 'strictly increasing'),
    ({'times': (0.0, math.inf)}, 'not finite'),
    ({'positions': np.zeros((2, 8))}, r'positions: expected shape \(N, 9\)'),
    ({'positions': np.full((2, 9), np.nan)}, 'positions: entry 0 at waypoint 0 is not finite'),
    ({'positions': np.zeros((3, 9))}, r'positions: expected shape \(2, 9\)'),
    ({'names': GENERALIZED_COORDS[:8] + ('bogus',)}, r"unknown \['bogus'\]"),
    ({'names': GENERALIZED_COORDS[:8] + GENERALIZED_COORDS[:1]}, 'repeated'),
    ({'accelerations': np.zeros((2, 9))}, 'accelerations given without velocities'),
    ({'velocities': np.zeros((2, 9)), 'start_velocity': np.zeros(9)}, 'only apply'),
    ({'start_velocity': np.zeros(3)}, 'start_velocity'),
    ({'frame_id': 'world'}, "frame_id 'world' is not one of"),
    ({'boundary': 'free'}, 'boundary'),
]


@pytest.mark.parametrize('override, match', BAD)
def test_constructor_rejects_bad_input(override, match):
    kw = {'times': (0.0, 1.0), 'positions': np.zeros((2, 9))}
    kw.update(override)
    with pytest.raises(TrajectoryError, match=match):
        JointTrajectory(kw.pop('times'), kw.pop('positions'), **kw)


def test_joint_reference_validates():
    with pytest.raises(TrajectoryError, match='q'):
        JointReference(t=0.0, q=np.zeros(8), q_dot=np.zeros(9), q_ddot=np.zeros(9))
    ref = JointReference.at_rest(1.0, np.ones(9))
    with pytest.raises(ValueError):
        ref.q[0] = 2.0
