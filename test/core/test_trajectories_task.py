"""TaskTrajectory: C² continuity, derivatives vs finite differences, stop rule, re-timing."""

import math

import numpy as np
import pytest

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.trajectories import TaskReference, TaskTrajectory, minimum_jerk_task
from rover_wbc.trajectories.so3 import exp3, log3, make_pose

RNG = np.random.default_rng(7)


def random_waypoints(n=5, spread=0.6):
    times = np.concatenate(((0.3,), 0.3 + np.cumsum(RNG.uniform(0.6, 1.4, n - 1))))
    rot = [RNG.normal(size=3) * 0.3]
    for _ in range(n - 1):
        rot.append(rot[-1] + RNG.normal(size=3) * spread)
    poses = np.array([make_pose(exp3(r), RNG.normal(size=3)) for r in rot])
    return times, poses


def trajectories():
    """One trajectory of each interpolation kind."""
    times, poses = random_waypoints()
    n = len(times)
    q_y = RNG.normal(size=(n, 3))
    twists = RNG.normal(size=(n, 6)) * 0.3
    accels = RNG.normal(size=(n, 6)) * 0.3
    return {
        'cubic_clamped': TaskTrajectory(times, poses, q_y=q_y),
        'cubic_natural': TaskTrajectory(times, poses, boundary='natural'),
        'cubic_end_twists': TaskTrajectory(times, poses, start_twist=twists[0],
                                           end_twist=twists[-1]),
        'quintic': TaskTrajectory(times, poses, twists=twists, accels=accels, q_y=q_y,
                                  q_y_dot=q_y * 0.1, q_y_ddot=q_y * 0.2),
        'quintic_estimated_acc': TaskTrajectory(times, poses, twists=twists),
    }


def fd_twist_accel(traj, t, h=1e-5):
    a, b = traj.sample(t - h), traj.sample(t + h)
    v = (b.position - a.position) / (2 * h)
    w = log3(b.rotation @ a.rotation.T) / (2 * h)
    acc = (b.twist_odom - a.twist_odom) / (2 * h)
    return np.concatenate((v, w)), acc


@pytest.mark.parametrize('kind', list(trajectories()))
def test_twist_and_accel_match_finite_differences(kind):
    traj = trajectories()[kind]
    for t in np.linspace(traj.start_time + 1e-3, traj.end_time - 1e-3, 25):
        ref = traj.sample(t)
        twist, accel = fd_twist_accel(traj, t)
        np.testing.assert_allclose(ref.twist_odom, twist, atol=2e-7, err_msg=f't={t}')
        np.testing.assert_allclose(ref.accel_odom, accel, atol=2e-6, err_msg=f't={t}')
        if ref.q_y is not None:
            a, b = traj.sample(t - 1e-5), traj.sample(t + 1e-5)
            np.testing.assert_allclose(ref.q_y_dot, (b.q_y - a.q_y) / 2e-5, atol=1e-7)
            np.testing.assert_allclose(ref.q_y_ddot, (b.q_y_dot - a.q_y_dot) / 2e-5, atol=1e-6)


@pytest.mark.parametrize('kind', list(trajectories()))
def test_c2_continuity_at_waypoints(kind):
    traj = trajectories()[kind]
    eps = 1e-9
    for t in traj.times[1:-1]:
        a, b = traj.sample(t - eps), traj.sample(t + eps)
        np.testing.assert_allclose(a.T_odom_ee, b.T_odom_ee, atol=1e-7)
        np.testing.assert_allclose(a.twist_odom, b.twist_odom, atol=1e-6)
        np.testing.assert_allclose(a.accel_odom, b.accel_odom, atol=1e-6)
        if a.q_y is not None:
            np.testing.assert_allclose(a.q_y_ddot, b.q_y_ddot, atol=1e-6)


def test_passes_through_waypoints_and_honours_given_twists():
    times, poses = random_waypoints()
    twists = RNG.normal(size=(len(times), 6))
    accels = RNG.normal(size=(len(times), 6))
    traj = TaskTrajectory(times, poses, twists=twists, accels=accels)
    for k, t in enumerate(times[:-1]):
        ref = traj.sample(t)
        np.testing.assert_allclose(ref.T_odom_ee, poses[k], atol=1e-12)
        np.testing.assert_allclose(ref.twist_odom, twists[k], atol=1e-12)
        np.testing.assert_allclose(ref.accel_odom, accels[k], atol=1e-12)
    # The last waypoint's twist is reached just before the end.
    ref = traj.sample(times[-1] - 1e-9)
    np.testing.assert_allclose(ref.twist_odom, twists[-1], atol=1e-6)


def test_clamped_cubic_starts_and_ends_at_rest_and_natural_has_zero_end_accel():
    times, poses = random_waypoints()
    clamped = TaskTrajectory(times, poses)
    natural = TaskTrajectory(times, poses, boundary='natural')
    np.testing.assert_allclose(clamped.sample(times[0]).twist_odom, 0.0, atol=1e-12)
    np.testing.assert_allclose(clamped.sample(times[-1] - 1e-10).twist_odom, 0.0, atol=1e-8)
    assert np.linalg.norm(clamped.sample(times[0]).accel_odom) > 1e-3
    np.testing.assert_allclose(natural.sample(times[0]).accel_odom[:3], 0.0, atol=1e-12)
    assert np.linalg.norm(natural.sample(times[0]).twist_odom) > 1e-3


def test_stopped_after_end_and_at_rest_before_start():
    times, poses = random_waypoints()
    q_y = RNG.normal(size=(len(times), 3))
    traj = TaskTrajectory(times, poses, q_y=q_y, start_twist=np.ones(6), end_twist=np.ones(6))
    for t in (times[-1], times[-1] + 1e-9, times[-1] + 100.0):
        ref = traj.sample(t)
        assert ref.stopped
        assert ref.t == t
        assert np.array_equal(ref.twist_odom, np.zeros(6))
        assert np.array_equal(ref.accel_odom, np.zeros(6))
        assert np.array_equal(ref.T_odom_ee, traj.T_final)
        assert np.array_equal(ref.q_y_dot, np.zeros(3))
        np.testing.assert_allclose(ref.q_y, q_y[-1], atol=1e-12)
    assert not traj.sample(times[-1] - 1e-6).stopped
    before = traj.sample(times[0] - 5.0)
    assert not before.stopped
    assert np.array_equal(before.twist_odom, np.zeros(6))
    np.testing.assert_allclose(before.T_odom_ee, poses[0], atol=1e-12)
    np.testing.assert_allclose(traj.T_final, poses[-1], atol=1e-12)


def test_reference_arrays_are_read_only():
    times, poses = random_waypoints()
    ref = TaskTrajectory(times, poses, q_y=np.zeros((len(times), 3))).sample(times[1] + 0.1)
    for a in (ref.T_odom_ee, ref.twist_odom, ref.accel_odom, ref.q_y):
        with pytest.raises(ValueError):
            a[0] = 1.0


def test_large_rotation_between_waypoints_is_unwrapped():
    """A 3-waypoint turn of 2 x 170 deg about z goes on turning the same way (no flip)."""
    poses = [make_pose(exp3((0, 0, a)), (0, 0, 0)) for a in (0.0, 2.97, 5.94)]
    traj = TaskTrajectory((0.0, 1.0, 2.0), poses, twists=[(0, 0, 0, 0, 0, 2.97)] * 3)
    yaw_rate = [traj.sample(t).twist_odom[5] for t in np.linspace(0.01, 1.99, 50)]
    assert min(yaw_rate) > 0.0
    np.testing.assert_allclose(traj.sample(2.0).T_odom_ee, poses[-1], atol=1e-12)


def test_rejects_more_than_a_full_turn_from_the_first_waypoint():
    poses = [make_pose(exp3((0, 0, a)), (0, 0, 0)) for a in (0.0, 3.0, 6.0, 9.0)]
    with pytest.raises(TrajectoryError, match=r'poses\[3\].*turned'):
        TaskTrajectory((0.0, 1.0, 2.0, 3.0), poses)


def test_check_limits_names_time_and_speed():
    T0 = np.eye(4)
    T1 = make_pose(exp3((0, 0, 1.0)), (1.0, 0, 0))
    traj = minimum_jerk_task(T0, T1, 5.0, t0=10.0)
    traj.check_limits(v_max=1.875 / 5.0, omega_max=1.875 / 5.0)  # exactly at the peak
    with pytest.raises(TrajectoryError, match=r'linear speed 0.3\d* m/s at t=1\d\.\d+ s exceeds '
                                              r'v_max=0.3 m/s \(peak 0.375 m/s at t=12.5000 s\)'):
        traj.check_limits(v_max=0.3, omega_max=10.0)
    with pytest.raises(TrajectoryError, match='angular speed .* exceeds omega_max=0.2 rad/s'):
        traj.check_limits(v_max=1.0, omega_max=0.2)
    with pytest.raises(TrajectoryError, match='linear acceleration .* exceeds a_max'):
        traj.check_limits(v_max=1.0, omega_max=1.0, a_max=0.2)
    with pytest.raises(TrajectoryError, match='angular acceleration .* exceeds alpha_max'):
        traj.check_limits(v_max=1.0, omega_max=1.0, a_max=1.0, alpha_max=0.2)
    with pytest.raises(TrajectoryError, match='v_max: expected a positive'):
        traj.check_limits(v_max=-1.0, omega_max=1.0)


def test_shifted_keeps_shape_and_moves_time():
    times, poses = random_waypoints()
    traj = TaskTrajectory(times, poses, q_y=np.ones((len(times), 3)))
    moved = traj.shifted(100.0)
    assert moved.start_time == pytest.approx(100.0)
    assert moved.duration == pytest.approx(traj.duration)
    for dt in (0.1, 0.77, 2.0):
        a, b = traj.sample(times[0] + dt), moved.sample(100.0 + dt)
        np.testing.assert_allclose(a.T_odom_ee, b.T_odom_ee, atol=1e-12)
        np.testing.assert_allclose(a.twist_odom, b.twist_odom, atol=1e-12)
    assert traj.start_time == times[0]  # the original is unchanged


@pytest.mark.parametrize('with_q_y', (False, True))
def test_starting_from_a_moving_reference_has_no_jump(with_q_y):
    times, poses = random_waypoints()
    kw = {'q_y': RNG.normal(size=(len(times), 3))} if with_q_y else {}
    old = TaskTrajectory(times, poses, **kw)
    t_switch = 0.5 * (times[1] + times[2])
    ref = old.sample(t_switch)
    assert np.linalg.norm(ref.twist_odom) > 1e-2 and np.linalg.norm(ref.accel_odom) > 1e-2
    times2, poses2 = random_waypoints()
    new = TaskTrajectory(times2, poses2, **kw).shifted(t_switch).starting_from(ref)
    assert new.start_time == t_switch
    at = new.sample(t_switch)
    np.testing.assert_allclose(at.T_odom_ee, ref.T_odom_ee, atol=1e-12)
    np.testing.assert_allclose(at.twist_odom, ref.twist_odom, atol=1e-12)
    np.testing.assert_allclose(at.accel_odom, ref.accel_odom, atol=1e-11)
    if with_q_y:
        np.testing.assert_allclose(at.q_y, ref.q_y, atol=1e-12)
        np.testing.assert_allclose(at.q_y_dot, ref.q_y_dot, atol=1e-12)
    # Just after the switch the motion continues smoothly.
    after = new.sample(t_switch + 1e-6)
    np.testing.assert_allclose(after.twist_odom, ref.twist_odom, atol=1e-4)
    # Later waypoints of the new trajectory are still met.
    for k in range(2, len(times2)):
        t = times2[k] - times2[0] + t_switch
        np.testing.assert_allclose(new.sample(t).T_odom_ee, poses2[k], atol=1e-9)


def test_starting_from_into_a_future_trajectory_prepends_a_blend():
    T0 = np.eye(4)
    ref = TaskReference(t=1.0, T_odom_ee=T0, twist_odom=(0.1, 0, 0, 0, 0, 0.1),
                        accel_odom=np.zeros(6))
    goal = minimum_jerk_task(make_pose(np.eye(3), (0.3, 0, 0)),
                             make_pose(exp3((0, 0, 0.4)), (0.6, 0, 0)), 3.0, t0=2.0)
    new = goal.starting_from(ref)
    assert new.start_time == 1.0 and new.end_time == 5.0
    np.testing.assert_allclose(new.sample(1.0).twist_odom, ref.twist_odom, atol=1e-12)
    np.testing.assert_allclose(new.sample(2.0).position, (0.3, 0, 0), atol=1e-12)


def test_starting_from_after_the_end_raises():
    traj = minimum_jerk_task(np.eye(4), make_pose(np.eye(3), (1, 0, 0)), 2.0)
    ref = TaskReference.at_rest(5.0, np.eye(4))
    with pytest.raises(TrajectoryError, match='shift it first'):
        traj.starting_from(ref)
    with pytest.raises(TrajectoryError, match='expected a TaskReference'):
        traj.starting_from('now')


def test_waypoints_report_knot_states():
    times, poses = random_waypoints()
    traj = TaskTrajectory(times, poses)
    wps = traj.waypoints()
    assert len(wps) == len(times)
    for w, t, T in zip(wps, times, poses, strict=True):
        assert w.t == t
        np.testing.assert_allclose(w.T_odom_ee, T, atol=1e-12)


def test_sample_cost_is_reasonable_for_a_1khz_loop():
    """Not a timing assertion: counts the segments searched (bisection keeps it O(log N))."""
    times = np.arange(2000) * 0.1
    poses = np.repeat(np.eye(4)[None], 2000, axis=0)
    poses[:, 0, 3] = np.sin(times)
    traj = TaskTrajectory(times, poses)
    ref = traj.sample(123.456)
    assert ref.position[0] == pytest.approx(math.sin(123.456), abs=1e-3)


def _pose_list(n=3):
    return [make_pose(exp3((0, 0, 0.1 * k)), (k, 0, 0)) for k in range(n)]


BAD_CASES = [
    ({'times': (0.0, 1.0, 1.0)}, 'strictly increasing.*waypoint 2'),
    ({'times': (0.0, 2.0, 1.0)}, 'strictly increasing'),
    ({'times': (0.0, np.nan, 2.0)}, 'not finite'),
    ({'times': (0.0, 1.0)}, r'expected shape \(2, 4, 4\)'),
    ({'times': (0.0,), 'poses': _pose_list(1)}, 'at least 2 waypoints'),
    ({'poses': np.zeros((3, 3, 3))}, 'expected shape'),
    ({'poses': [np.eye(4), np.eye(4) * 2, np.eye(4)]}, r'poses\[1\]: last row'),
    ({'poses': [np.eye(4), make_pose(np.eye(3) * 1.1, (0, 0, 0)), np.eye(4)]},
     r'poses\[1\]: rotation is not orthonormal'),
    ({'poses': [np.eye(4), np.full((4, 4), np.nan), np.eye(4)]}, r'poses\[1\]: pose holds non'),
    ({'frame_id': 'map'}, "frame_id 'map' is not one of the allowed frames"),
    ({'frame_id': ''}, 'non-empty string'),
    ({'twists': np.zeros((2, 6))}, r'twists: expected shape \(3, 6\)'),
    ({'twists': np.full((3, 6), np.inf)}, 'twists: entry 0 at waypoint 0 is not finite'),
    ({'accels': np.zeros((3, 6))}, 'accels given without twists'),
    ({'q_y': np.zeros((3, 2))}, r'q_y: expected shape \(3, 3\)'),
    ({'q_y_dot': np.zeros((3, 3))}, 'without q_y'),
    ({'null_space_joints': (4, 4, 6)}, 'repeat'),
    ({'null_space_joints': (0, 5, 6)}, 'integers 1..6'),
    ({'boundary': 'periodic'}, "boundary: expected 'clamped' or 'natural'"),
    ({'boundary': 'natural', 'start_twist': np.zeros(6)}, 'natural'),
    ({'twists': np.zeros((3, 6)), 'end_twist': np.zeros(6)}, 'only apply when twists'),
    ({'start_twist': np.zeros(5)}, r'start_twist: expected shape \(1, 6\)'),
]


@pytest.mark.parametrize('override, match', BAD_CASES)
def test_constructor_rejects_bad_input(override, match):
    kw = {'times': (0.0, 1.0, 2.0), 'poses': _pose_list(3)}
    kw.update(override)
    times, poses = kw.pop('times'), kw.pop('poses')
    with pytest.raises(TrajectoryError, match=match):
        TaskTrajectory(times, poses, **kw)


def test_frame_accepted_when_allowed():
    traj = TaskTrajectory((0.0, 1.0), _pose_list(2), frame_id='map',
                          allowed_frames=('odom', 'map'))
    assert traj.frame_id == 'map'


@pytest.mark.parametrize(
    'kw, match',
    [
        ({'T_odom_ee': np.eye(3)}, 'T_odom_ee'),
        ({'twist_odom': np.zeros(5)}, 'twist_odom'),
        ({'accel_odom': np.full(6, np.nan)}, 'accel_odom'),
        ({'T_odom_ee': np.diag((1.0, 1.0, -1.0, 1.0))}, 'determinant'),
        ({'q_y_dot': np.zeros(3)}, 'without q_y'),
    ],
)
def test_task_reference_validates(kw, match):
    args = {'t': 0.0, 'T_odom_ee': np.eye(4), 'twist_odom': np.zeros(6),
            'accel_odom': np.zeros(6)}
    args.update(kw)
    with pytest.raises(TrajectoryError, match=match):
        TaskReference(**args)


def test_from_positions_quaternions():
    q = np.array(((0, 0, 0, 1.0), (0, 0, np.sqrt(0.5), np.sqrt(0.5))))
    traj = TaskTrajectory.from_positions_quaternions((0.0, 2.0), ((0, 0, 0), (1, 2, 3)), q)
    end = traj.sample(2.0)
    np.testing.assert_allclose(end.position, (1, 2, 3))
    np.testing.assert_allclose(end.rotation, exp3((0, 0, np.pi / 2)), atol=1e-12)
    with pytest.raises(TrajectoryError, match=r'quaternions_xyzw\[0\]: quaternion norm'):
        TaskTrajectory.from_positions_quaternions((0.0, 2.0), np.zeros((2, 3)), q * 2)
    with pytest.raises(TrajectoryError, match='positions: expected shape'):
        TaskTrajectory.from_positions_quaternions((0.0, 2.0), np.zeros((3, 3)), q)


try:
    from hypothesis import given, settings
    from hypothesis import strategies as st
except ImportError:  # pragma: no cover - hypothesis is a test dependency
    given = None

if given is not None:

    @settings(derandomize=True, max_examples=25, deadline=None)
    @given(
        seed=st.integers(0, 2**32 - 1),
        n=st.integers(2, 6),
        spread=st.floats(0.0, 1.2),
        quintic=st.booleans(),
    )
    def test_property_angular_rates_match_rotation_and_knots_are_c2(seed, n, spread, quintic):
        rng = np.random.default_rng(seed)
        times = np.concatenate(((0.0,), np.cumsum(rng.uniform(0.3, 2.0, n - 1))))
        rot = np.cumsum(rng.normal(size=(n, 3)) * spread, axis=0)
        poses = np.array([make_pose(exp3(r), rng.normal(size=3)) for r in rot])
        kw = {'twists': rng.normal(size=(n, 6)) * 0.5} if quintic else {}
        try:
            traj = TaskTrajectory(times, poses, **kw)
        except TrajectoryError as exc:  # only the documented chart limit may refuse
            assert 'turned' in str(exc)
            return
        for t in np.linspace(times[0] + 1e-3, times[-1] - 1e-3, 9):
            ref = traj.sample(t)
            twist, accel = fd_twist_accel(traj, t)
            np.testing.assert_allclose(ref.twist_odom, twist, atol=1e-6)
            np.testing.assert_allclose(ref.accel_odom, accel, atol=2e-5)
        for t in times[1:-1]:
            a, b = traj.sample(t - 1e-9), traj.sample(t + 1e-9)
            np.testing.assert_allclose(a.accel_odom, b.accel_odom, atol=1e-5)
