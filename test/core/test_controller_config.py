"""ControllerConfig, the PARAMETERS schema and the preset parameter files."""

import dataclasses
from pathlib import Path

import pytest

from rover_wbc.controller_config import (
    PARAMETERS,
    PARAMETERS_BY_NAME,
    ControllerConfig,
    load_parameter_file,
)
from rover_wbc.exceptions import ConfigError
from rover_wbc.robot_state import ControlMode, PlatformMode

CONFIG = Path(__file__).resolve().parents[2] / 'config'


def test_schema_covers_every_field_once():
    names = [p.name for p in PARAMETERS]
    assert len(names) == len(set(names))
    cfg = ControllerConfig.default()
    flat = cfg.to_parameters()
    assert set(flat) == set(names)
    for p in PARAMETERS:
        assert p.description and isinstance(p.unit, str)
        assert p.coerce(p.default) == p.coerce(flat[p.name])


def test_round_trip_and_partial_update():
    cfg = ControllerConfig.default()
    assert ControllerConfig.from_parameters(cfg.to_parameters()) == cfg
    new = cfg.with_parameters({'task.k_trans': [100, 200, 300], 'platform_mode': 'velocity'})
    assert new.task.k_trans == (100.0, 200.0, 300.0)
    assert new.platform_mode is PlatformMode.VELOCITY
    assert cfg.task.k_trans == (750.0, 750.0, 750.0)  # frozen original unchanged
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.platform_mode = PlatformMode.VELOCITY


@pytest.mark.parametrize(
    ('mapping', 'message'),
    [
        ({'task.omega': [1, 2, 3]}, 'task.omega: unknown controller parameter'),
        ({'task.omega_x': [1, 2]}, 'task.omega_x: expected 6 values, got 2'),
        ({'task.omega_x': [1, 2, 3, 4, 5, -1]}, r'task.omega_x\[5\]: -1.0 is below the minimum'),
        ({'limits.v_ref_max': float('nan')}, 'limits.v_ref_max: must be finite'),
        ({'limits.v_ref_max': 'fast'}, 'limits.v_ref_max: expected a number'),
        ({'limits.v_ref_max': 50.0}, 'limits.v_ref_max: 50.0 is above the maximum 5.0 m/s'),
        ({'platform_mode': 'hover'}, "platform_mode: 'hover' is not one of"),
        ({'damping.update_period': 2.5}, 'damping.update_period: expected an integer'),
        ({'task.null_space_joints': [4, 4, 6]}, 'must be distinct'),
        ({'regulation.null_space_joint': 2}, 'must be one of task.null_space_joints'),
        ({'limits.v_eps': 0.4, 'limits.v_ref_max': 0.3}, 'limits.v_eps'),
        ({'joint.zeta': True}, 'joint.zeta: expected a number'),
    ],
)
def test_bad_values_raise_config_error_with_reason(mapping, message):
    with pytest.raises(ConfigError, match=message):
        ControllerConfig.from_parameters(mapping)


def test_non_strict_ignores_node_keys_and_non_mapping_is_refused():
    cfg = ControllerConfig.from_parameters({'rate_hz': 1000.0}, strict=False)
    assert cfg == ControllerConfig.default()
    with pytest.raises(ConfigError, match='expected a mapping'):
        ControllerConfig.from_parameters([('platform_mode', 'torque')])


def test_read_only_changes_are_listed():
    cfg = ControllerConfig.default()
    other = cfg.with_parameters({'control_mode': 'joint', 'task.k_rot': [1.0, 1.0, 1.0]})
    assert cfg.read_only_changes(other) == ('control_mode',)
    assert PARAMETERS_BY_NAME['control_mode'].read_only
    assert not PARAMETERS_BY_NAME['platform_mode'].read_only


def test_presets_hold_table_1_gains():
    e1 = ControllerConfig.from_file(CONFIG / 'exp1.yaml', strict=True)
    assert e1.control_mode is ControlMode.JOINT
    assert e1.joint.omega[:3] == (0.1, 0.1, 0.1)
    assert e1.joint.k[:3] == (1500.0, 1500.0, 150.0)
    assert e1.joint.zeta == 0.5 and e1.damping.method == 'scalar' and e1.damping.mass == 42.0
    e2 = ControllerConfig.from_file(CONFIG / 'exp2.yaml', strict=True)
    assert e2.task.omega_x == (0.7, 0.5, 0.5, 0.1, 0.1, 0.1)
    assert e2.task.k_trans == (750.0,) * 3 and e2.task.k_rot == (75.0,) * 3
    assert e2.task.zeta == (0.7,) * 6 and e2.task.l_ns == (0.1,) * 3
    assert e2.task.g_ns == (50.0,) * 3 and e2.damping.method == 'double_diagonalization'
    e3 = ControllerConfig.from_file(CONFIG / 'exp3.yaml', strict=True)
    assert e3.task.omega_x == (0.7, 0.5, 0.5, 0.3, 0.1, 0.1)
    assert e3.task.k_trans == (525.0,) * 3 and e3.task.k_rot == (52.5, 17.5, 17.5)
    assert e3.task.g_ns == (3.0,) * 3
    hw = ControllerConfig.from_file(CONFIG / 'hardware.yaml')
    assert hw.platform_mode is PlatformMode.VELOCITY
    sim = ControllerConfig.from_file(CONFIG / 'sim.yaml')
    assert sim.task == e2.task


def test_parameter_file_errors(tmp_path):
    with pytest.raises(ConfigError, match='cannot read'):
        load_parameter_file(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('other_node:\n  ros__parameters: {a: 1}\n')
    with pytest.raises(ConfigError, match="no ros__parameters for node 'wbc_node'"):
        load_parameter_file(bad)
    nested = tmp_path / 'nested.yaml'
    nested.write_text(
        '/**:\n  ros__parameters:\n    limits: {v_ref_max: 0.2}\n'
        'wbc_node:\n  ros__parameters:\n    task.k_rot: [1.0, 2.0, 3.0]\n'
    )
    flat = load_parameter_file(nested)
    assert flat == {'limits.v_ref_max': 0.2, 'task.k_rot': [1.0, 2.0, 3.0]}
    cfg = ControllerConfig.from_parameters(flat)
    assert cfg.limits.v_ref_max == 0.2 and cfg.task.k_rot == (1.0, 2.0, 3.0)
