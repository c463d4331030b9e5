"""Gain presets, trajectory files and plant options of the experiment runs (no simulation)."""

from pathlib import Path

import pytest

from rover_wbc.exceptions import ConfigError
from rover_wbc.experiments.experiment import RunOptions
from rover_wbc.experiments.factory import (
    config_path,
    controller_parameters,
    reference_end_time,
    trajectory_kind,
)
from rover_wbc.experiments.registry import get_experiment

ROOT = Path(__file__).resolve().parents[2]
EXP2_FILE = ROOT / 'config' / 'trajectories' / 'exp2_cartesian.yaml'


def test_presets_hold_table_1_and_the_run_overrides():
    p1 = controller_parameters('exp1.yaml', RunOptions(platform_mode='torque'))
    assert p1['control_mode'] == 'joint' and p1['damping.method'] == 'scalar'
    assert list(p1['joint.k'][:3]) == [1500.0, 1500.0, 150.0]
    p3 = controller_parameters('exp3.yaml', RunOptions(
        platform_mode='velocity', config_overrides={'wgc.model': 'observer'}))
    assert p3['platform_mode'] == 'velocity' and p3['wgc.model'] == 'observer'
    assert list(p3['task.k_rot']) == [52.5, 17.5, 17.5]
    with pytest.raises(ConfigError, match='not found'):
        config_path('no_such_file.yaml')


def test_trajectory_file_sets_control_mode_and_duration():
    assert trajectory_kind(EXP2_FILE) == 'task'
    opts = RunOptions(trajectory_file=EXP2_FILE)
    p1 = controller_parameters('exp1.yaml', opts)
    assert p1['control_mode'] == 'task'  # follows the file, not the joint-space preset
    end = reference_end_time(EXP2_FILE, 0.5)
    assert end == pytest.approx(0.5 + 22.5)
    exp2 = get_experiment('exp2')
    assert exp2.duration_of(opts) == pytest.approx(end + exp2.settle_time)
    assert exp2.duration_of(opts.replace(duration=5.0)) == 5.0


def test_run_options_reject_bad_values(tmp_path):
    with pytest.raises(ConfigError):
        RunOptions(platform_mode='admittance')
    with pytest.raises(ConfigError):
        RunOptions(terrain='ice')
    with pytest.raises(ConfigError):
        RunOptions(duration=0.0)
    with pytest.raises(ConfigError):
        RunOptions(payload_mass=-1.0)
    with pytest.raises(ConfigError):
        RunOptions(seed=-2)
    bad = tmp_path / 'bad.yaml'
    bad.write_text('type: spline\n')
    with pytest.raises(ConfigError, match='task or joint'):
        trajectory_kind(bad)
    with pytest.raises(ConfigError):
        get_experiment('exp4')
