"""Unit tests of the diagnostics status and the ControllerState filling."""

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
import pytest

from rover_wbc.controller_diagnostics import ControllerDiagnostics
from rover_wbc.nodes.diagnostics import NodeSnapshot, diagnostic_array, level_and_message
from rover_wbc.nodes.loop_timing import TimingSummary
from rover_wbc.nodes.message_conversion import (
    diagnostics_finite,
    fill_controller_state,
    matrix_from_pose,
)
from rover_wbc.robot_state import ControlMode, Phase, PlatformMode
from rover_wbc_msgs.msg import ControllerState


def snapshot(**kw):
    base = {
        'phase': 'hold', 'platform_mode': 'torque', 'control_mode': 'task', 'faults': '',
        'stopped': False, 'started': True, 'held': False, 'trigger': 'timer',
        'timing': TimingSummary(period_p50=0.001, period_p99=0.0012, period_max=0.004,
                                compute_p50=0.0002, compute_p99=0.0004, compute_max=0.001,
                                rate=999.5, overruns=3, cycles=1000),
        'input_ages': {'joint_states': 0.001, 'odom': float('inf')},
        'refused': {'joint_states': 0, 'odom': 2}, 'refused_since_report': 0,
        'goals_accepted': 1, 'goals_refused': 2, 'last_goal': 'goal_pose: accepted',
        'recording': '',
    }
    base.update(kw)
    return NodeSnapshot(**base)


def test_levels():
    assert level_and_message(snapshot())[0] == DiagnosticStatus.OK
    assert level_and_message(snapshot(started=False))[0] == DiagnosticStatus.WARN
    assert level_and_message(snapshot(refused_since_report=4))[0] == DiagnosticStatus.WARN
    level, message = level_and_message(snapshot(stopped=True, faults='stale_odom: no odom'))
    assert level == DiagnosticStatus.ERROR and 'stale_odom' in message


def test_array_values():
    array = diagnostic_array(snapshot(), Time(sec=5))
    status = array.status[0]
    values = {kv.key: kv.value for kv in status.values}
    assert status.name.startswith('wbc_node')
    assert values['period_p99_ms'] == '1.200' and values['compute_p50_ms'] == '0.200'
    assert values['overruns'] == '3' and values['loop_rate_hz'] == '999.50'
    assert values['odom_age_ms'] == 'never' and values['odom_refused'] == '2'
    assert array.header.stamp.sec == 5


def diagnostics(**kw):
    T = np.eye(4)
    T[:3, 3] = (1.0, 2.0, 0.5)
    fields = {
        'stamp': 1.0, 'phase': Phase.TRACKING, 'platform_mode': PlatformMode.VELOCITY,
        'control_mode': ControlMode.TASK, 'x_tilde': np.arange(6.0),
        'q_tilde': np.arange(9.0), 's': np.arange(7.0), 'tau': np.zeros(7), 'V': 3.0,
        'V_kin': 1.0, 'V_pot': 1.5, 'V_ns': 0.5, 'V_dot_model': 0.0, 'beta_ref': 0.1,
        'kappa_ref': 0.2, 'v_ref': 0.3, 'v_ref_dot': 0.0, 'beta_ref_dot': 0.0,
        'kappa_ref_dot': 0.0, 'beta': 0.11, 'kappa': 0.21, 'v': 0.31, 'tau_wgc': 0.0,
        'saturated_torque': True, 'saturated_v_ref': False, 'saturated_kappa': True,
        'saturated_steering_rate': False, 'singular': False, 'T_odom_ee': T,
        'T_odom_ee_des': np.eye(4),
    }
    fields.update(kw)
    return ControllerDiagnostics(**fields)


def test_fill_controller_state():
    msg = ControllerState()
    timing = snapshot().timing
    fill_controller_state(msg, diagnostics(), timing, Time(sec=1))
    assert msg.phase == ControllerState.PHASE_TRACKING
    assert msg.platform_mode == ControllerState.PLATFORM_VELOCITY
    assert list(msg.task_error) == list(range(6)) and list(msg.velocity_error) == list(range(7))
    assert (msg.lyapunov, msg.lyapunov_kinetic, msg.lyapunov_potential,
            msg.lyapunov_null_space) == (3.0, 1.0, 1.5, 0.5)
    assert (msg.v_ref, msg.v) == (0.3, 0.31)
    assert msg.torque_saturated and msg.kappa_saturated and not msg.v_ref_saturated
    np.testing.assert_allclose(matrix_from_pose(msg.ee_pose)[:3, 3], (1.0, 2.0, 0.5))
    assert msg.period_p99 == 0.0012 and msg.overruns == 3 and msg.cycles == 1000
    fill_controller_state(msg, None, timing, Time(sec=2), phase=Phase.STOPPED,
                          platform_mode=PlatformMode.TORQUE)
    assert msg.phase == ControllerState.PHASE_STOPPED
    assert msg.platform_mode == ControllerState.PLATFORM_TORQUE
    assert not any(msg.task_error) and msg.lyapunov == 0.0


@pytest.mark.parametrize('field', ['x_tilde', 'T_odom_ee_des', 'V', 'v_ref'])
def test_diagnostics_finite_detects_nan(field):
    assert diagnostics_finite(diagnostics())
    d = diagnostics()
    value = getattr(d, field)
    if isinstance(value, np.ndarray):
        bad = np.array(value)
        bad.flat[1] = np.nan
    else:
        bad = float('nan')
    object.__setattr__(d, field, bad)
    assert not diagnostics_finite(d)
