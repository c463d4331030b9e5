"""Unit tests of the message checks and conversions (no spinning)."""

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from sensor_msgs.msg import JointState

from rover_wbc.exceptions import MessageError, NonFiniteError
from rover_wbc.names import ALL_JOINTS, ARM_JOINTS, DRIVE_JOINTS, STEER_JOINTS
from rover_wbc.nodes.message_conversion import (
    CommandMessages,
    JointStateParser,
    OdometryParser,
    check_age,
    matrix_from_pose,
    pose_from_matrix,
    quaternion_from_rotation,
    robot_state_from,
    seconds_to_stamp,
    stamp_to_seconds,
)
from rover_wbc.robot_state import PlatformMode, WholeBodyCommand
from rover_wbc_msgs.msg import ArmTorqueCommand, SteeringCommand, WheelCommand


def joint_state(names=ALL_JOINTS, stamp=(12, 500_000_000)):
    msg = JointState()
    msg.header.stamp = Time(sec=stamp[0], nanosec=stamp[1])
    msg.name = list(names)
    n = len(names)
    msg.position = [0.1 * i for i in range(n)]
    msg.velocity = [0.01 * i for i in range(n)]
    msg.effort = [1.0 * i for i in range(n)]
    return msg


def odometry(x=1.0, y=-2.0, theta=0.3, vx=0.2, vy=0.05, wz=0.1):
    msg = Odometry()
    msg.header.stamp = Time(sec=12, nanosec=500_000_000)
    msg.header.frame_id = 'odom'
    msg.child_frame_id = 'base_link'
    msg.pose.pose.position.x = x
    msg.pose.pose.position.y = y
    msg.pose.pose.orientation.z = math.sin(theta / 2)
    msg.pose.pose.orientation.w = math.cos(theta / 2)
    msg.twist.twist.linear.x = vx
    msg.twist.twist.linear.y = vy
    msg.twist.twist.angular.z = wz
    return msg


def test_joint_state_reordered_and_extra_ignored():
    names = list(reversed(ALL_JOINTS)) + ['gripper_finger_1']
    msg = joint_state(names)
    sample = JointStateParser().parse(msg)
    # value of joint ALL_JOINTS[k] is 0.1 * (its index in the message)
    expected = [0.1 * names.index(n) for n in ALL_JOINTS]
    np.testing.assert_allclose(sample.position, expected)
    np.testing.assert_allclose(sample.steering_angles, expected[:4])
    assert sample.stamp == pytest.approx(12.5)
    assert not sample.position.flags.writeable


def test_joint_state_missing_joint_refused():
    names = [n for n in ALL_JOINTS if n != ARM_JOINTS[2]]
    with pytest.raises(MessageError, match='missing joint.*j2n6s300_joint_3'):
        JointStateParser().parse(joint_state(names))


def test_joint_state_duplicate_name_refused():
    names = list(ALL_JOINTS) + [STEER_JOINTS[0]]
    with pytest.raises(MessageError, match='appears twice'):
        JointStateParser().parse(joint_state(names))


@pytest.mark.parametrize('field', ['position', 'velocity'])
def test_joint_state_size_mismatch_refused(field):
    msg = joint_state()
    setattr(msg, field, list(getattr(msg, field))[:-1])
    with pytest.raises(MessageError, match=f'14 names but 13 {field[:5]}'):
        JointStateParser().parse(msg)


def test_joint_state_effort_may_be_empty_but_not_short():
    msg = joint_state()
    msg.effort = []
    np.testing.assert_array_equal(JointStateParser().parse(msg).effort, np.zeros(14))
    msg.effort = [0.0] * 3
    with pytest.raises(MessageError, match='efforts'):
        JointStateParser().parse(msg)


@pytest.mark.parametrize('bad', [float('nan'), float('inf')])
def test_joint_state_non_finite_refused(bad):
    msg = joint_state()
    velocity = list(msg.velocity)
    velocity[ALL_JOINTS.index(DRIVE_JOINTS[1])] = bad
    msg.velocity = velocity
    with pytest.raises(NonFiniteError, match='drive_fr'):
        JointStateParser().parse(msg)


def test_joint_state_non_finite_in_ignored_joint_is_fine():
    names = list(ALL_JOINTS) + ['extra']
    msg = joint_state(names)
    position = list(msg.position)
    position[-1] = float('nan')
    msg.position = position
    assert np.isfinite(JointStateParser().parse(msg).position).all()


def test_joint_state_parser_cache_follows_name_changes():
    parser = JointStateParser()
    parser.parse(joint_state())
    msg = joint_state(list(reversed(ALL_JOINTS)))
    sample = parser.parse(msg)
    assert sample.position[0] == pytest.approx(0.1 * 13)


def test_odometry_rotated_to_odom_axes():
    theta = 0.3
    sample = OdometryParser().parse(odometry(theta=theta))
    np.testing.assert_allclose(sample.q_platform, (1.0, -2.0, theta))
    c, s = math.cos(theta), math.sin(theta)
    np.testing.assert_allclose(sample.q_dot_platform, (c * 0.2 - s * 0.05, s * 0.2 + c * 0.05,
                                                       0.1))


@pytest.mark.parametrize('attr, value, match', [
    ('frame', 'map', "frame_id is 'map'"),
    ('child', 'base_footprint', "child_frame_id is 'base_footprint'"),
])
def test_odometry_wrong_frames_refused(attr, value, match):
    msg = odometry()
    if attr == 'frame':
        msg.header.frame_id = value
    else:
        msg.child_frame_id = value
    with pytest.raises(MessageError, match=match):
        OdometryParser().parse(msg)


def test_odometry_nan_and_bad_quaternion_refused():
    msg = odometry()
    msg.twist.twist.linear.x = float('nan')
    with pytest.raises(NonFiniteError, match='vx'):
        OdometryParser().parse(msg)
    msg = odometry()
    msg.pose.pose.orientation.w = 2.0
    with pytest.raises(MessageError, match='norm'):
        OdometryParser().parse(msg)


def test_check_age():
    assert check_age('x', 10.0, 10.01, 0.05) == pytest.approx(0.01)
    with pytest.raises(MessageError, match='old'):
        check_age('x', 10.0, 10.2, 0.05)
    with pytest.raises(MessageError, match='future'):
        check_age('x', 10.2, 10.0, 0.05)
    assert check_age('x', 10.0, 0.0, 0.05) == 0.0  # sim time before the first /clock


def test_robot_state_from_samples():
    joints = JointStateParser().parse(joint_state())
    odom = OdometryParser().parse(odometry())
    state = robot_state_from(joints, odom)
    np.testing.assert_allclose(state.q[:3], odom.q_platform)
    np.testing.assert_allclose(state.q[3:], joints.position[8:])
    np.testing.assert_allclose(state.q_dot[3:], joints.velocity[8:])
    np.testing.assert_allclose(state.wheel_rates, joints.velocity[4:8])
    np.testing.assert_allclose(state.arm_efforts, joints.effort[8:])
    assert state.stamp == joints.stamp


def test_stamp_round_trip():
    stamp = Time()
    seconds_to_stamp(1234.000123456, stamp)
    assert (stamp.sec, stamp.nanosec) == (1234, 123456)
    assert stamp_to_seconds(stamp) == pytest.approx(1234.000123456)


def test_pose_round_trip(rng):
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = rng.normal(size=3)
        pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = q
        T = matrix_from_pose(pose)
        np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
        back = Pose()
        pose_from_matrix(T, back)
        q_back = np.array([back.orientation.x, back.orientation.y, back.orientation.z,
                           back.orientation.w])
        assert abs(abs(q_back @ q) - 1.0) < 1e-12
        np.testing.assert_allclose(quaternion_from_rotation(T[:3, :3]), q_back)


def test_command_messages_filled_in_wheel_order():
    msgs = CommandMessages(SteeringCommand, WheelCommand, ArmTorqueCommand)
    command = WholeBodyCommand(
        steering_angles=[0.1, 0.2, 0.3, 0.4],
        steering_rates=[0.0, 0.0, 0.1, 0.0],
        platform_mode=PlatformMode.VELOCITY,
        wheel_torques=np.zeros(4),
        wheel_rates=[1.0, 2.0, 3.0, 4.0],
        arm_torques=[1, 2, 3, 4, 5, 6],
    )
    stamp = Time(sec=3, nanosec=7)
    steering, wheel, arm = msgs.fill(command, stamp)
    assert list(steering.joint_names) == list(STEER_JOINTS)
    assert list(wheel.joint_names) == list(DRIVE_JOINTS)
    assert list(arm.joint_names) == list(ARM_JOINTS)
    assert list(steering.position) == [0.1, 0.2, 0.3, 0.4]
    assert wheel.mode == WheelCommand.MODE_VELOCITY
    assert list(wheel.velocity) == [1.0, 2.0, 3.0, 4.0]
    assert list(arm.effort) == [1, 2, 3, 4, 5, 6]
    assert steering.header.stamp == stamp and arm.header.stamp == stamp


def test_command_messages_refuse_non_finite():
    msgs = CommandMessages(SteeringCommand, WheelCommand, ArmTorqueCommand)
    command = WholeBodyCommand.safe_stop(np.zeros(4))
    object.__setattr__(command, 'arm_torques', np.array([0, 0, np.nan, 0, 0, 0]))
    with pytest.raises(NonFiniteError, match='arm_torques'):
        msgs.fill(command, Time())
