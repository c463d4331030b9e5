"""Minimum-jerk point-to-point motions and their timing within limits."""

import math

import numpy as np
import pytest

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.trajectories import (
    minimum_duration,
    minimum_jerk_joint,
    minimum_jerk_task,
    quintic_time_scaling,
)
from rover_wbc.trajectories.so3 import exp3, log3, make_pose

T_START = make_pose(exp3((0.1, -0.2, 0.3)), (1.0, 2.0, 0.5))
T_GOAL = make_pose(exp3((0.9, 0.4, -1.2)), (1.4, 1.7, 0.9))


def test_time_scaling_boundary_values():
    s, ds, dds = quintic_time_scaling(np.array((0.0, 0.5, 1.0)))
    np.testing.assert_allclose(s, (0.0, 0.5, 1.0))
    np.testing.assert_allclose(ds, (0.0, 1.875, 0.0))
    np.testing.assert_allclose(dds, (0.0, 0.0, 0.0))


def test_task_boundary_conditions_and_straight_geodesic_path():
    traj = minimum_jerk_task(T_START, T_GOAL, 4.0, t0=2.0, q_y_start=(0.1, 0.2, 0.3),
                             q_y_goal=(0.5, 0.2, 0.0))
    start, end = traj.sample(2.0), traj.sample(6.0 - 1e-12)
    np.testing.assert_allclose(start.T_odom_ee, T_START, atol=1e-12)
    np.testing.assert_allclose(end.T_odom_ee, T_GOAL, atol=1e-9)
    for ref in (start, end):
        np.testing.assert_allclose(ref.twist_odom, 0.0, atol=1e-9)
        np.testing.assert_allclose(ref.accel_odom, 0.0, atol=1e-8)
    np.testing.assert_allclose(traj.sample(6.0).q_y, (0.5, 0.2, 0.0), atol=1e-12)
    r_goal = log3(T_START[:3, :3].T @ T_GOAL[:3, :3])
    d_goal = T_GOAL[:3, 3] - T_START[:3, 3]
    for t in (2.5, 3.3, 4.0, 5.1):
        s = quintic_time_scaling((t - 2.0) / 4.0)[0]
        ref = traj.sample(t)
        np.testing.assert_allclose(ref.position, T_START[:3, 3] + s * d_goal, atol=1e-12)
        np.testing.assert_allclose(ref.rotation, T_START[:3, :3] @ exp3(s * r_goal), atol=1e-12)
        # Angular velocity stays along the fixed axis R_start r_goal.
        axis = T_START[:3, :3] @ r_goal
        np.testing.assert_allclose(np.cross(ref.twist_odom[3:], axis), 0.0, atol=1e-12)


def test_task_peak_speed_is_1_875_times_mean():
    traj = minimum_jerk_task(T_START, T_GOAL, 4.0)
    mid = traj.sample(2.0)
    dist = np.linalg.norm(T_GOAL[:3, 3] - T_START[:3, 3])
    angle = np.linalg.norm(log3(T_START[:3, :3].T @ T_GOAL[:3, :3]))
    assert np.linalg.norm(mid.twist_odom[:3]) == pytest.approx(1.875 * dist / 4.0, rel=1e-12)
    assert np.linalg.norm(mid.twist_odom[3:]) == pytest.approx(1.875 * angle / 4.0, rel=1e-12)
    speeds = [np.linalg.norm(traj.sample(t).twist_odom[:3]) for t in np.linspace(0, 4, 401)]
    assert max(speeds) == pytest.approx(1.875 * dist / 4.0, rel=1e-9)


@pytest.mark.parametrize('limits', [(0.1, 10.0, None, None), (10.0, 0.2, None, None),
                                    (10.0, 10.0, 0.05, None), (10.0, 10.0, 10.0, 0.05)])
def test_minimum_duration_reaches_exactly_the_binding_limit(limits):
    v_max, omega_max, a_max, alpha_max = limits
    d = minimum_duration(T_START, T_GOAL, v_max, omega_max, a_max, alpha_max)
    traj = minimum_jerk_task(T_START, T_GOAL, d)
    traj.check_limits(v_max, omega_max, a_max, alpha_max, dt=1e-3)
    shorter = minimum_jerk_task(T_START, T_GOAL, d * 0.98)
    with pytest.raises(TrajectoryError, match='exceeds'):
        shorter.check_limits(v_max, omega_max, a_max, alpha_max, dt=1e-3)


def test_minimum_duration_of_a_null_move_is_the_floor():
    assert minimum_duration(T_START, T_START, 0.5, 0.5) == 0.1
    assert minimum_duration(T_START, T_START, 0.5, 0.5, min_duration=2.0) == 2.0


def test_joint_minimum_jerk():
    q0 = np.zeros(9)
    q1 = np.arange(9) * 0.1
    traj = minimum_jerk_joint(q0, q1, 2.0, t0=1.0)
    np.testing.assert_allclose(traj.sample(2.0).q, 0.5 * q1, atol=1e-12)
    np.testing.assert_allclose(traj.sample(2.0).q_dot, 1.875 * q1 / 2.0, atol=1e-12)
    np.testing.assert_allclose(traj.sample(1.0).q_ddot, 0.0, atol=1e-12)
    assert traj.sample(3.0).stopped


@pytest.mark.parametrize('duration', (0.0, -1.0, math.nan, 'long'))
def test_bad_duration(duration):
    with pytest.raises(TrajectoryError, match='duration'):
        minimum_jerk_task(T_START, T_GOAL, duration)
    with pytest.raises(TrajectoryError, match='duration'):
        minimum_jerk_joint(np.zeros(9), np.ones(9), duration)


def test_bad_poses_and_limits():
    with pytest.raises(TrajectoryError, match='rotation is not orthonormal'):
        minimum_jerk_task(T_START, np.diag((2.0, 1.0, 1.0, 1.0)), 1.0)
    with pytest.raises(TrajectoryError, match='omega_max'):
        minimum_duration(T_START, T_GOAL, 0.5, 0.0)
    with pytest.raises(TrajectoryError, match='q_y_goal given without q_y_start'):
        minimum_jerk_task(T_START, T_GOAL, 1.0, q_y_goal=(0, 0, 0))
    with pytest.raises(TrajectoryError, match='positions'):
        minimum_jerk_joint(np.zeros(8), np.ones(9), 1.0)
