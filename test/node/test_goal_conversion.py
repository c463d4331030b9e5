"""Unit tests of goal messages → trajectories, with refusals and their reasons."""

import math

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import PoseStamped
import numpy as np
import pytest
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from rover_wbc.exceptions import MessageError, NonFiniteError, RoverWbcError, TrajectoryError
from rover_wbc.names import GENERALIZED_COORDS
from rover_wbc.nodes.goal_conversion import (
    GoalContext,
    GoalLimits,
    goal_pose_trajectory,
    joint_trajectory_from_msg,
    null_space_joint_numbers,
    platform_transform,
    task_trajectory_from_msg,
)
from rover_wbc.nodes.message_conversion import pose_from_matrix
from rover_wbc_msgs.msg import TaskTrajectory, TaskTrajectoryPoint

LIMITS = GoalLimits(
    ee_speed_max=0.3, ee_angular_speed_max=1.0, platform_speed_max=0.5,
    platform_yaw_rate_max=0.5, joint_velocity_max=(0.6,) * 3 + (0.8,) * 3,
    pose_speed=0.1, pose_angular_speed=0.3, pose_min_duration=1.0)


def ee_pose(x=1.0, y=0.0, z=0.5, yaw=0.0):
    T = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    T[:2, :2] = ((c, -s), (s, c))
    T[:3, 3] = (x, y, z)
    return T


def context(now=10.0):
    return GoalContext(now=now, T_odom_base=platform_transform((0.5, 0.0, 0.0)),
                       T_odom_ee_des=ee_pose(), q_des=np.linspace(0.0, 0.8, 9),
                       null_space_joints=(4, 5, 6))


def duration(t):
    return Duration(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)))


def task_msg(times=(0.0, 2.0, 4.0), dx=(0.0, 0.1, 0.2), frame='odom'):
    msg = TaskTrajectory()
    msg.header.frame_id = frame
    msg.hold_final = True
    for t, d in zip(times, dx):
        p = TaskTrajectoryPoint(time_from_start=duration(t))
        pose_from_matrix(ee_pose(x=1.0 + d), p.pose)
        msg.points.append(p)
    return msg


def test_task_trajectory_starts_now_and_matches_points():
    traj = task_trajectory_from_msg(task_msg(), context(), LIMITS)
    assert traj.start_time == pytest.approx(10.0) and traj.end_time == pytest.approx(14.0)
    np.testing.assert_allclose(traj.sample(12.0).T_odom_ee[:3, 3], (1.1, 0.0, 0.5), atol=1e-9)
    assert traj.hold_final


def test_task_trajectory_in_base_frame_transformed():
    traj = task_trajectory_from_msg(task_msg(frame='base_link'), context(), LIMITS)
    np.testing.assert_allclose(traj.sample(14.0).T_odom_ee[:3, 3], (1.7, 0.0, 0.5), atol=1e-9)


def test_single_late_point_gets_current_reference_first():
    msg = task_msg(times=(3.0,), dx=(0.1,))
    traj = task_trajectory_from_msg(msg, context(), LIMITS)
    np.testing.assert_allclose(traj.sample(10.0).T_odom_ee, ee_pose(), atol=1e-12)
    np.testing.assert_allclose(traj.sample(13.0).T_odom_ee, ee_pose(x=1.1), atol=1e-12)


@pytest.mark.parametrize('build, error, match', [
    (lambda: task_msg(times=(0.0, 2.0, 2.0)), TrajectoryError, 'times not increasing at point 2'),
    (lambda: task_msg(frame='map'), TrajectoryError, "unknown frame 'map'"),
    (lambda: task_msg(times=(0.0, 0.2, 0.4), dx=(0.0, 0.1, 0.2)), TrajectoryError,
     'exceeds v_max'),
    (lambda: TaskTrajectory(), MessageError, 'no points'),
])
def test_task_trajectory_refusals(build, error, match):
    with pytest.raises(error, match=match):
        task_trajectory_from_msg(build(), context(), LIMITS)


def test_task_trajectory_nan_refused():
    msg = task_msg()
    msg.points[1].pose.position.y = float('nan')
    with pytest.raises(NonFiniteError, match='points\\[1\\]'):
        task_trajectory_from_msg(msg, context(), LIMITS)


def test_task_trajectory_in_the_past_refused():
    msg = task_msg()
    msg.header.stamp.sec = 2  # ends at 6 s, now is 10 s
    with pytest.raises(TrajectoryError, match='before the current time'):
        task_trajectory_from_msg(msg, context(), LIMITS)


def test_task_trajectory_null_space_checks():
    msg = task_msg()
    msg.null_space_joint_names = ['j2n6s300_joint_1', 'j2n6s300_joint_5', 'j2n6s300_joint_6']
    with pytest.raises(TrajectoryError, match='controller uses'):
        task_trajectory_from_msg(msg, context(), LIMITS)
    msg = task_msg()
    msg.points[0].null_space_positions = [0.1, 0.2, 0.3]
    with pytest.raises(TrajectoryError, match='every point'):
        task_trajectory_from_msg(msg, context(), LIMITS)
    with pytest.raises(MessageError, match='not an arm joint'):
        null_space_joint_numbers(['steer_fl'])


def test_partial_twists_refused():
    msg = task_msg()
    msg.points[0].has_twist = True
    with pytest.raises(TrajectoryError, match='has_twist'):
        task_trajectory_from_msg(msg, context(), LIMITS)


def joint_msg(times=(1.0, 3.0), shift=0.1, names=GENERALIZED_COORDS):
    msg = JointTrajectory()
    msg.joint_names = list(names)
    q_des = np.linspace(0.0, 0.8, 9)  # context().q_des, canonical order
    q0 = q_des[[GENERALIZED_COORDS.index(n) if n in GENERALIZED_COORDS else 0 for n in names]]
    for k, t in enumerate(times):
        msg.points.append(JointTrajectoryPoint(positions=list(q0 + shift * (k + 1)),
                                               time_from_start=duration(t)))
    return msg


def test_joint_trajectory_prepends_current_reference():
    traj = joint_trajectory_from_msg(joint_msg(), context(), LIMITS)
    np.testing.assert_allclose(traj.sample(10.0).q, np.linspace(0.0, 0.8, 9), atol=1e-12)
    np.testing.assert_allclose(traj.sample(13.0).q, np.linspace(0.0, 0.8, 9) + 0.2, atol=1e-12)


def test_joint_trajectory_any_name_order():
    names = list(reversed(GENERALIZED_COORDS))
    msg = joint_msg(names=names)
    traj = joint_trajectory_from_msg(msg, context(), LIMITS)
    last = np.array(msg.points[-1].positions)[[names.index(n) for n in GENERALIZED_COORDS]]
    np.testing.assert_allclose(traj.sample(13.0).q, last, atol=1e-12)


@pytest.mark.parametrize('mutate, error, match', [
    (lambda m: setattr(m, 'joint_names', list(GENERALIZED_COORDS[:-1]) + ['steer_fl']),
     TrajectoryError, 'missing'),
    (lambda m: setattr(m.points[1], 'positions', [0.0] * 8), MessageError, '9 positions'),
    (lambda m: setattr(m.points[1], 'positions', [float('nan')] + [0.0] * 8), NonFiniteError,
     'platform_x'),
    (lambda m: setattr(m.header, 'frame_id', 'map'), TrajectoryError, "unknown frame 'map'"),
    (lambda m: setattr(m.points[1], 'time_from_start', duration(0.5)), TrajectoryError,
     'times not increasing'),
    (lambda m: setattr(m.points[1], 'positions', list(np.linspace(0, 0.8, 9) + 5.0)),
     TrajectoryError, 'exceeds'),
])
def test_joint_trajectory_refusals(mutate, error, match):
    msg = joint_msg()
    mutate(msg)
    with pytest.raises(error, match=match):
        joint_trajectory_from_msg(msg, context(), LIMITS)


def pose_msg(T, frame='odom'):
    msg = PoseStamped()
    msg.header.frame_id = frame
    pose_from_matrix(T, msg.pose)
    return msg


def test_goal_pose_minimum_jerk_within_limits():
    traj = goal_pose_trajectory(pose_msg(ee_pose(x=1.3, yaw=0.2)), context(), LIMITS)
    # 0.3 m at a peak of 0.1 m/s: T = 1.875 * 0.3 / 0.1 = 5.625 s
    assert traj.duration == pytest.approx(5.625)
    assert traj.start_time == pytest.approx(10.0)
    np.testing.assert_allclose(traj.sample(10.0).T_odom_ee, ee_pose(), atol=1e-12)
    np.testing.assert_allclose(traj.sample(20.0).T_odom_ee, ee_pose(x=1.3, yaw=0.2), atol=1e-9)
    traj.check_limits(0.1 + 1e-9, 0.3)
    short = goal_pose_trajectory(pose_msg(ee_pose(x=1.001)), context(), LIMITS)
    assert short.duration == pytest.approx(1.0)


def test_goal_pose_refusals():
    with pytest.raises(TrajectoryError, match='unknown frame'):
        goal_pose_trajectory(pose_msg(ee_pose(), frame='camera'), context(), LIMITS)
    bad = pose_msg(ee_pose())
    bad.pose.orientation.w = float('nan')
    with pytest.raises(RoverWbcError):
        goal_pose_trajectory(bad, context(), LIMITS)
