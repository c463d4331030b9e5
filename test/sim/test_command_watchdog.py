"""The command watchdog's state machine and the bridge's command parsing (ROS-free)."""

from types import SimpleNamespace

import numpy as np
import pytest

from rover_wbc.bridge import CommandWatchdog, WatchdogStatus
from rover_wbc.bridge.setpoints import arm_from_msg, combine, drive_from_msg, steering_from_msg
from rover_wbc.exceptions import ConfigError, MessageError, NonFiniteError
from rover_wbc.names import ARM_JOINTS, DRIVE_JOINTS, STEER_JOINTS
from rover_wbc.robot_state import PlatformMode


def _feed_all(w, now):
    for c in w.channels:
        w.feed(c, now)


def test_waiting_until_every_channel_came():
    w = CommandWatchdog(0.1)
    assert w.status is WatchdogStatus.WAITING
    w.feed('steering', 0.0)
    w.feed('wheel', 0.0)
    check = w.check(0.01)
    assert not check.ok and not check.tripped_now and check.stale == ('arm',)
    w.feed('arm', 0.02)
    assert w.check(0.03).ok


def test_trips_once_and_auto_resumes():
    w = CommandWatchdog(0.1, auto_resume=True)
    _feed_all(w, 0.0)
    assert w.check(0.05).ok
    w.feed('steering', 0.08)
    w.feed('wheel', 0.08)
    first = w.check(0.15)  # arm is 0.15 s old
    assert not first.ok and first.tripped_now and first.stale == ('arm',)
    second = w.check(0.16)
    assert not second.ok and not second.tripped_now
    assert w.trip_count == 1
    _feed_all(w, 0.2)
    back = w.check(0.21)
    assert back.ok and back.resumed_now


def test_without_auto_resume_only_resume_leaves_the_trip():
    w = CommandWatchdog(0.1, auto_resume=False)
    _feed_all(w, 0.0)
    w.check(0.0)
    assert w.check(0.5).tripped_now
    assert not w.resume(0.5)  # still stale
    _feed_all(w, 0.6)
    assert not w.check(0.61).ok  # fresh, but latched
    assert w.resume(0.62)
    assert w.check(0.63).ok


def test_forced_trip_and_reset():
    w = CommandWatchdog(0.1)
    _feed_all(w, 0.0)
    w.check(0.0)
    assert w.trip() and not w.trip()
    assert w.status is WatchdogStatus.TRIPPED
    w.reset()
    assert w.status is WatchdogStatus.WAITING and w.stale_channels(0.0) == w.channels
    with pytest.raises(ConfigError):
        w.feed('gripper', 0.0)
    with pytest.raises(ConfigError):
        CommandWatchdog(0.0)
    with pytest.raises(ConfigError):
        CommandWatchdog(0.1, channels=('a', 'a'))


def _header(sec=1, nanosec=5):
    return SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=nanosec))


def test_parse_and_reorder_commands():
    names = list(reversed(STEER_JOINTS))
    steering = steering_from_msg(
        SimpleNamespace(header=_header(), joint_names=names, position=[4.0, 3.0, 2.0, 1.0],
                        velocity=[])
    )
    np.testing.assert_array_equal(steering.angles, [1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(steering.rates, 0.0)
    assert steering.stamp_ns == 1_000_000_005
    drive = drive_from_msg(
        SimpleNamespace(header=_header(), joint_names=list(DRIVE_JOINTS), mode=1,
                        torque=[], velocity=[1.0, 2.0, 3.0, 4.0])
    )
    assert drive.mode is PlatformMode.VELOCITY
    np.testing.assert_array_equal(drive.rates, [1.0, 2.0, 3.0, 4.0])
    arm = arm_from_msg(
        SimpleNamespace(header=_header(), joint_names=list(ARM_JOINTS), effort=[0.5] * 6)
    )
    cmd = combine(steering, drive, arm)
    assert cmd.platform_mode is PlatformMode.VELOCITY
    np.testing.assert_array_equal(cmd.arm_torques, 0.5)


@pytest.mark.parametrize(
    ('fields', 'error'),
    [
        ({'joint_names': list(STEER_JOINTS[:3])}, MessageError),
        ({'joint_names': list(DRIVE_JOINTS)}, MessageError),
        ({'position': [0.0] * 3}, MessageError),
        ({'velocity': [0.0] * 2}, MessageError),
        ({'position': [0.0, float('nan'), 0.0, 0.0]}, NonFiniteError),
    ],
)
def test_malformed_steering_commands_are_refused(fields, error):
    msg = SimpleNamespace(header=_header(), joint_names=list(STEER_JOINTS),
                          position=[0.0] * 4, velocity=[])
    for k, v in fields.items():
        setattr(msg, k, v)
    with pytest.raises(error):
        steering_from_msg(msg)


def test_malformed_wheel_and_arm_commands_are_refused():
    base = {'header': _header(), 'joint_names': list(DRIVE_JOINTS), 'torque': [0.0] * 4,
            'velocity': []}
    with pytest.raises(MessageError, match='mode'):
        drive_from_msg(SimpleNamespace(mode=7, **base))
    with pytest.raises(MessageError, match='velocity'):
        drive_from_msg(SimpleNamespace(mode=1, **base))  # velocity mode without rates
    assert drive_from_msg(SimpleNamespace(mode=0, **base)).mode is PlatformMode.TORQUE
    with pytest.raises(NonFiniteError):
        arm_from_msg(SimpleNamespace(header=_header(), joint_names=list(ARM_JOINTS),
                                     effort=[0.0] * 5 + [float('inf')]))
