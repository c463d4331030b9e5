"""Unit tests of the input watchdog, latched faults, safe stop and torque limits."""

import numpy as np
import pytest

from rover_wbc.exceptions import ConfigError, NonFiniteError
from rover_wbc.nodes.safety import (
    Fault,
    InputWatchdog,
    SafetyMonitor,
    enforce_torque_limits,
    safe_stop_command,
)
from rover_wbc.robot_state import PlatformMode, WholeBodyCommand


def test_watchdog_waiting_fresh_stale():
    w = InputWatchdog({'joint_states': 0.05, 'odom': 0.1})
    assert w.stale(100.0) == []  # never received: waiting, not stale
    assert not w.all_received
    w.feed('joint_states', 10.0)
    w.feed('odom', 10.0)
    assert w.all_received
    assert w.stale(10.04) == []
    assert w.stale(10.06) == ['joint_states']
    assert w.stale(10.2) == ['joint_states', 'odom']
    assert w.age('odom', 10.2) == pytest.approx(0.2)
    w.set_timeouts({'joint_states': 1.0})
    assert w.stale(10.2) == ['odom']


def test_watchdog_refuses_bad_timeout():
    with pytest.raises(ConfigError, match='odom'):
        InputWatchdog({'odom': 0.0})


def test_faults_latch_until_cleared():
    m = SafetyMonitor()
    assert not m.stopped
    assert m.trip(Fault.STALE_ODOM, 'no odom', 1.0)
    assert not m.trip(Fault.STALE_ODOM, 'again', 2.0)
    assert m.trip(Fault.EMERGENCY_STOP, 'button', 3.0)
    assert m.stopped and m.trips == 2
    assert 'stale_odom: no odom' in m.describe()
    cleared = m.clear()
    assert [r.fault for r in cleared] == [Fault.STALE_ODOM, Fault.EMERGENCY_STOP]
    assert not m.stopped and m.describe() == ''


def test_safe_stop_command():
    steering = np.array([0.1, -0.2, 0.3, -0.4])
    c = safe_stop_command(steering, arm_velocity=[1.0, -1.0, 0, 0, 0, 10.0], arm_damping=2.0,
                          arm_torque_limits=[30.5] * 3 + [6.8] * 3)
    np.testing.assert_array_equal(c.steering_angles, steering)
    np.testing.assert_array_equal(c.steering_rates, np.zeros(4))
    assert c.platform_mode is PlatformMode.VELOCITY
    np.testing.assert_array_equal(c.wheel_rates, np.zeros(4))
    np.testing.assert_array_equal(c.wheel_torques, np.zeros(4))
    np.testing.assert_allclose(c.arm_torques, [-2.0, 2.0, 0, 0, 0, -6.8])
    unknown = safe_stop_command(steering, arm_velocity=None, arm_damping=2.0)
    np.testing.assert_array_equal(unknown.arm_torques, np.zeros(6))


def test_safe_stop_refuses_bad_input():
    with pytest.raises(NonFiniteError):
        safe_stop_command([0, 0, np.nan, 0])
    with pytest.raises(ConfigError):
        safe_stop_command(np.zeros(4), np.zeros(6), arm_damping=-1.0)


def test_torque_limits_enforced():
    command = WholeBodyCommand(
        steering_angles=np.zeros(4), steering_rates=np.zeros(4),
        platform_mode=PlatformMode.TORQUE, wheel_torques=[25.0, -30.0, 1.0, 0.0],
        wheel_rates=np.zeros(4), arm_torques=[40.0, 0, 0, -7.0, 0, 0])
    arm_limits = [30.5] * 3 + [6.8] * 3
    limited, clipped = enforce_torque_limits(command, arm_limits, [20.0] * 4)
    assert clipped and limited.saturated
    np.testing.assert_allclose(limited.wheel_torques, [20.0, -20.0, 1.0, 0.0])
    np.testing.assert_allclose(limited.arm_torques, [30.5, 0, 0, -6.8, 0, 0])
    same, clipped = enforce_torque_limits(limited, arm_limits, [20.0] * 4)
    assert same is limited and not clipped
