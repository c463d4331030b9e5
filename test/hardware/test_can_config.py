"""ArmBusConfig: the shipped YAML, and every kind of bad value refused with a ConfigError."""

from __future__ import annotations

from pathlib import Path

from can_emulator import arm_config_data as _data
import numpy as np
import pytest

from rover_wbc.exceptions import ConfigError, ShapeError
from rover_wbc.hardware.can_arm import ArmBusConfig, ArmStates, CanBusConfig, JointDriveConfig
from rover_wbc.names import ARM_JOINTS

REPO = Path(__file__).resolve().parents[2]
YAML = REPO / 'config' / 'arm_can.yaml'


def test_shipped_yaml_loads():
    config = ArmBusConfig.from_yaml(YAML)
    assert config.interface == 'socketcan'
    assert [d.joint for d in config.drives] == list(ARM_JOINTS)
    assert [d.node_id for d in config.drives] == [1, 2, 3, 4, 5, 6]
    assert [d.torque_limit_nm for d in config.drives] == [30.5] * 3 + [6.8] * 3
    assert config.buses[0].channel == 'can0' and config.buses[0].bitrate == 1_000_000
    assert config.loads[0].fits
    assert config.heartbeat_detection_bound_s == pytest.approx(0.034)


def test_from_dict_defaults_and_drive_lookup():
    config = ArmBusConfig.from_dict(_data())
    assert config.arm_period_s == pytest.approx(0.01)
    assert config.bus_load_limit == 0.7
    assert config.drive(ARM_JOINTS[3]).node_id == 4
    # floor(6.8 / 3.6 * 1000): the drive-side limit never exceeds the configured one.
    assert config.drive(ARM_JOINTS[3]).max_torque_permille == 1888
    with pytest.raises(ConfigError, match='unknown arm joint'):
        config.drive('elbow')


def _refused(match: str, mutate) -> None:
    data = _data()
    mutate(data)
    with pytest.raises(ConfigError, match=match):
        ArmBusConfig.from_dict(data)


def test_unknown_and_missing_keys():
    _refused('unknown keys', lambda d: d.update(arm_rate=100.0))
    _refused("missing key 'buses'", lambda d: d.pop('buses'))
    _refused('exactly the keys', lambda d: d['joints'][ARM_JOINTS[0]].pop('node_id'))
    _refused('exactly the keys', lambda d: d['buses'][0].update(fd=True))
    _refused('map exactly the joints', lambda d: d['joints'].pop(ARM_JOINTS[5]))


def test_torque_limits_capped_at_actuator_peak():
    _refused('torque_limit_nm must be <= 30.5',
             lambda d: d['joints'][ARM_JOINTS[0]].update(torque_limit_nm=31.0))
    _refused('torque_limit_nm must be <= 6.8',
             lambda d: d['joints'][ARM_JOINTS[4]].update(torque_limit_nm=7.0))
    _refused('finite and > 0',
             lambda d: d['joints'][ARM_JOINTS[1]].update(torque_limit_nm=float('nan')))
    _refused('int16', lambda d: d['joints'][ARM_JOINTS[1]].update(rated_torque_nm=0.0005))


def test_node_ids_and_layout():
    _refused('node id', lambda d: d['joints'][ARM_JOINTS[0]].update(node_id=128))
    _refused('node id', lambda d: d['joints'][ARM_JOINTS[0]].update(node_id=True))
    _refused('node ids must be distinct', lambda d: d['joints'][ARM_JOINTS[1]].update(node_id=1))
    _refused('master_node_id 127 is also', lambda d: d['joints'][ARM_JOINTS[1]].update(
        node_id=127))
    _refused('exactly one bus', lambda d: d['buses'][0]['joints'].pop())
    _refused('exactly one bus', lambda d: d['buses'].append(
        {'channel': 'can1', 'bitrate': 1_000_000, 'joints': [ARM_JOINTS[0]]}))
    _refused('distinct', lambda d: d['buses'].append(
        {'channel': 'can0', 'bitrate': 1_000_000, 'joints': [ARM_JOINTS[0]]}))
    _refused('bitrate must be one of', lambda d: d['buses'][0].update(bitrate=2_000_000))


def test_timing_values():
    _refused('arm_rate_hz must be <= 1000', lambda d: d.update(arm_rate_hz=2000.0))
    _refused('arm_rate_hz must be finite', lambda d: d.update(arm_rate_hz=0.0))
    _refused('arm_rate_hz must be a number', lambda d: d.update(arm_rate_hz='fast'))
    _refused('must exceed heartbeat_period_s', lambda d: d.update(heartbeat_timeout_s=0.010))
    _refused('whole number of milliseconds', lambda d: d.update(heartbeat_period_s=0.0105))
    _refused('drive_heartbeat_timeout_s', lambda d: d.update(drive_heartbeat_timeout_s=0.005))
    _refused('watchdog_period_s', lambda d: d.update(watchdog_period_s=0.5))
    _refused('bus_load_limit must be <= 1', lambda d: d.update(bus_load_limit=1.5))


def test_dataclass_constructors_check_too():
    with pytest.raises(ConfigError, match='unknown arm joint'):
        JointDriveConfig('wrist', 1, 1.0, 1.0, 100)
    with pytest.raises(ConfigError, match='counts_per_rev'):
        JointDriveConfig(ARM_JOINTS[0], 1, 1.0, 1.0, 0)
    with pytest.raises(ConfigError, match='non-empty'):
        CanBusConfig('can0', 1_000_000, [])
    config = ArmBusConfig.from_dict(_data())
    with pytest.raises(ConfigError, match='in that order'):
        config.replace(drives=tuple(reversed(config.drives)))
    with pytest.raises(AttributeError):
        config.arm_rate_hz = 5.0


def test_yaml_errors(tmp_path):
    with pytest.raises(ConfigError, match='cannot read'):
        ArmBusConfig.from_yaml(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('arm_can: [1, 2\n')
    with pytest.raises(ConfigError, match='cannot read'):
        ArmBusConfig.from_yaml(bad)
    other = tmp_path / 'other.yaml'
    other.write_text('wheels: {}\n')
    with pytest.raises(ConfigError, match='arm_can'):
        ArmBusConfig.from_yaml(other)


def test_arm_states_checks_shapes():
    zeros = np.zeros(6)
    states = ArmStates(0.0, zeros, zeros, zeros, ('unknown',) * 6)
    assert states.joint(ARM_JOINTS[1]) == (0.0, 0.0, 0.0)
    with pytest.raises(ShapeError):
        ArmStates(0.0, np.zeros(5), zeros, zeros, ('unknown',) * 6)
    with pytest.raises(ConfigError):
        states.joint('elbow')
