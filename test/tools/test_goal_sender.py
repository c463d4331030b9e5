"""goal_sender's messages rebuild the same trajectory inside wbc_node.

A trajectory file is loaded, turned into the goal message the tool sends, and
converted back with the node's own goal conversion; the two trajectories must
agree (pose, twist) along the whole motion, for every example file.
"""

import pathlib

import numpy as np
import pytest

pytest.importorskip('rclpy', reason='rclpy not importable: run scripts/setup_env.sh')
pytest.importorskip('rover_wbc_msgs.msg', reason='rover_wbc_msgs not built')

from rover_wbc.description.jaco2 import READY_ARM_Q  # noqa: E402
from rover_wbc.nodes.goal_conversion import (  # noqa: E402
    GoalContext,
    GoalLimits,
    joint_trajectory_from_msg,
    task_trajectory_from_msg,
)
from rover_wbc.nodes.message_conversion import matrix_from_pose, pose_from_matrix  # noqa: E402
from rover_wbc.tools.goal_sender import joint_trajectory_msg, task_trajectory_msg  # noqa: E402
from rover_wbc.trajectories import load_trajectory_yaml  # noqa: E402
from rover_wbc.trajectories.so3 import log3  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
TASK_FILES = ['main_job.yaml', 'exp2_cartesian.yaml', 'square.yaml', 'exp3_line.yaml']
LIMITS = GoalLimits(ee_speed_max=0.5, ee_angular_speed_max=1.0, platform_speed_max=0.5,
                    platform_yaw_rate_max=1.0, joint_velocity_max=(1.0,) * 6,
                    pose_speed=0.1, pose_angular_speed=0.3, pose_min_duration=1.0)


def _start_pose():
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    T[:3, 3] = (0.65, -0.13, 0.6)
    return T


def _context(T_ee, q_des):
    return GoalContext(now=0.0, T_odom_base=np.eye(4), T_odom_ee_des=T_ee, q_des=q_des,
                       null_space_joints=(4, 5, 6))


def test_pose_message_round_trip():
    T = _start_pose()
    from geometry_msgs.msg import Pose

    msg = Pose()
    pose_from_matrix(T, msg)
    np.testing.assert_allclose(matrix_from_pose(msg), T, atol=1e-12)


@pytest.mark.parametrize('name', TASK_FILES)
def test_task_file_survives_the_message(name):
    T0 = _start_pose()
    q_y0 = np.array(READY_ARM_Q[3:])
    path = ROOT / 'config' / 'trajectories' / name
    sent = load_trajectory_yaml(path, start_pose=T0, start_q_y=q_y0)
    msg = task_trajectory_msg(sent)
    got = task_trajectory_from_msg(msg, _context(T0, np.concatenate(([0, 0, 0], READY_ARM_Q))),
                                   LIMITS)
    assert got.hold_final == sent.hold_final
    for t in np.linspace(0.0, sent.duration + 1.0, 97):
        a, b = sent.sample(t), got.sample(t + got.times[0] - sent.times[0])
        np.testing.assert_allclose(b.T_odom_ee[:3, 3], a.T_odom_ee[:3, 3], atol=1e-6)
        assert np.linalg.norm(log3(b.T_odom_ee[:3, :3] @ a.T_odom_ee[:3, :3].T)) < 1e-6
        np.testing.assert_allclose(b.twist_odom, a.twist_odom, atol=1e-6)


def test_joint_file_survives_the_message():
    q0 = np.concatenate(([0.3, -0.2, 0.1], READY_ARM_Q))
    sent = load_trajectory_yaml(ROOT / 'config' / 'trajectories' / 'joint_example.yaml',
                                start_q=q0)
    msg = joint_trajectory_msg(sent)
    got = joint_trajectory_from_msg(msg, _context(_start_pose(), q0), LIMITS)
    for t in np.linspace(0.0, sent.duration, 51):
        a, b = sent.sample(t), got.sample(t + got.times[0] - sent.times[0])
        np.testing.assert_allclose(b.q, a.q, atol=1e-6)
        np.testing.assert_allclose(b.q_dot, a.q_dot, atol=1e-6)
