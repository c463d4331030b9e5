"""Metrics, run log, pushes and tables of the experiments package, on synthetic data."""

import json
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rover_wbc.exceptions import ConfigError, NonFiniteError, ShapeError
from rover_wbc.experiments.comparison_table import comparison_table, display_value
from rover_wbc.experiments.disturbance import DisturbanceSchedule, PlatformHold, WrenchPulse
from rover_wbc.experiments.experiment_plant import GroundTruth
from rover_wbc.experiments.metrics import (
    distribution,
    platform_metrics,
    pose_errors,
    task_metrics,
    wrap_angle,
    write_json,
)
from rover_wbc.experiments.paper_results import PAPER_VALUES, paper_values
from rover_wbc.experiments.run_log import Recorder


def _poses(p, rotvecs):
    T = np.tile(np.eye(4), (len(p), 1, 1))
    T[:, :3, 3] = p
    T[:, :3, :3] = Rotation.from_rotvec(rotvecs).as_matrix()
    return T


def test_pose_errors_recover_known_offsets():
    rng = np.random.default_rng(7)
    n = 50
    p_des = rng.normal(size=(n, 3))
    r_des = rng.normal(scale=0.5, size=(n, 3))
    dp = rng.normal(scale=0.01, size=(n, 3))
    dr = rng.normal(scale=0.05, size=(n, 3))
    T_des = _poses(p_des, r_des)
    T_act = _poses(p_des + dp, r_des)
    # Actual orientation = exp(dr) R_des, so log(R R_des^T) = dr in world axes.
    T_act[:, :3, :3] = Rotation.from_rotvec(dr).as_matrix() @ T_des[:, :3, :3]
    p_err, r_err = pose_errors(T_des, T_act)
    np.testing.assert_allclose(p_err, dp, atol=1e-12)
    np.testing.assert_allclose(r_err, dr, atol=1e-9)


def test_task_metrics_rmse_max_final_and_window():
    t = np.linspace(0.0, 10.0, 1001)
    p_err = np.zeros((t.size, 3))
    p_err[:, 0] = 0.03  # constant 3 cm in x
    p_err[t > 8.0, 0] = 0.001  # after the stop: 1 mm
    p_err[500, 1] = 0.04  # one spike: |e| = 5 cm
    r_err = np.zeros((t.size, 3))
    r_err[:, 2] = 0.1
    m = task_metrics(t, p_err, r_err, 0.0, 8.0)
    in_window = t <= 8.0
    expected = math.sqrt((np.sum(in_window) * 0.03**2 + 0.04**2) / np.sum(in_window))
    assert m.rmse_trans_m == pytest.approx(expected)
    assert m.max_trans_m == pytest.approx(0.05)
    assert m.final_trans_m == pytest.approx(0.001)
    assert m.rmse_rot_rad == pytest.approx(0.1)
    d = m.to_dict()
    for key in ('rmse_trans_m', 'rmse_rot_rad', 'max_trans_m', 'max_rot_rad', 'final_trans_m',
                'final_rot_rad', 'rmse_x_m', 'max_y_m'):
        assert key in d
    assert d['rmse_x_m'] == pytest.approx(0.03)


def test_platform_metrics_wrap_heading():
    t = np.linspace(0.0, 1.0, 11)
    des = np.zeros((11, 3))
    des[:, 2] = math.pi - 0.01
    act = np.zeros((11, 3))
    act[:, 2] = -math.pi + 0.01  # 0.02 rad away across the wrap
    act[:, 0] = 0.02
    act[:, 1] = -0.01
    m = platform_metrics(t, des, act, 0.0, 1.0)
    assert m.rmse_axes['rmse_theta_rad'] == pytest.approx(0.02)
    assert m.rmse_axes['rmse_x_m'] == pytest.approx(0.02)
    assert m.max_axes['max_y_m'] == pytest.approx(0.01)
    assert m.rmse_trans_m == pytest.approx(math.hypot(0.02, 0.01))
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)


def test_metrics_reject_bad_input():
    t = np.linspace(0.0, 1.0, 5)
    with pytest.raises(ShapeError):
        task_metrics(t, np.zeros((4, 3)), np.zeros((5, 3)), 0.0, 1.0)
    with pytest.raises(ConfigError, match='holds no sample'):
        task_metrics(t, np.zeros((5, 3)), np.zeros((5, 3)), 2.0, 3.0)
    bad = np.zeros((5, 3))
    bad[2, 1] = np.nan
    with pytest.raises(NonFiniteError):
        task_metrics(t, bad, np.zeros((5, 3)), 0.0, 1.0)
    with pytest.raises(ShapeError):
        pose_errors(np.zeros((3, 4, 4)), np.zeros((2, 4, 4)))
    with pytest.raises(ConfigError):
        distribution([])


def test_distribution_and_json(tmp_path):
    d = distribution([4.0, 1.0, 3.0, 2.0])
    assert (d['min'], d['median'], d['max'], d['n']) == (1.0, 2.5, 4.0, 4)
    assert d['p90'] == pytest.approx(3.7)
    path = write_json(tmp_path / 'a' / 'm.json', {'x': np.float64(1.5), 'v': np.arange(3),
                                                  'bad': float('nan')})
    doc = json.loads(path.read_text())
    assert doc == {'x': 1.5, 'v': [0, 1, 2], 'bad': None}


def test_recorder_fixes_channels_and_shapes():
    r = Recorder(3)
    r.record(0.0, a=1.0, b=np.zeros(2))
    r.record(0.1, a=2.0, b=np.ones(2))
    with pytest.raises(ShapeError):
        r.record(0.2, a=3.0, b=np.ones(3))
    with pytest.raises(ConfigError, match='channels changed'):
        r.record(0.2, a=3.0)
    log = r.finish({'label': 'x'})
    assert log.t.tolist() == [0.0, 0.1]
    assert log['b'].shape == (2, 2)
    assert not log['a'].flags.writeable
    with pytest.raises(ConfigError, match='no channel'):
        log['c']
    r.record(0.2, a=3.0, b=np.ones(2))
    with pytest.raises(ConfigError, match='full'):
        r.record(0.3, a=3.0, b=np.ones(2))


def test_wrench_pulse_profile_and_schedule():
    p = WrenchPulse('ee', 1.0, 2.0, (0.0, 10.0, 0.0), ramp=0.5)
    assert p.scale(0.99) == 0.0 and p.scale(3.01) == 0.0
    assert p.scale(2.0) == 1.0
    assert p.scale(1.25) == pytest.approx(0.5)
    assert p.scale(2.75) == pytest.approx(0.5)
    s = DisturbanceSchedule((p, WrenchPulse('base', 1.5, 1.0, (5.0, 0.0, 0.0), ramp=0.0)))
    assert not s.needs_truth(2.0)
    np.testing.assert_allclose(s.wrench('ee', 2.0), [0, 10, 0, 0, 0, 0])
    np.testing.assert_allclose(s.wrench('base', 2.0), [5, 0, 0, 0, 0, 0])
    assert s.last_end == 3.0
    with pytest.raises(ConfigError):
        WrenchPulse('arm', 0.0, 1.0, (0, 0, 0))
    with pytest.raises(ConfigError):
        WrenchPulse('ee', 0.0, 1.0, (0, 0, 0), ramp=0.6)
    with pytest.raises(ShapeError):
        WrenchPulse('ee', 0.0, 1.0, (0, 0))


def test_paper_values_and_table():
    exp2_t = paper_values('exp2', 'torque')
    exp2_v = paper_values('exp2', 'velocity')
    assert exp2_t['rmse_trans_m'].value == pytest.approx(0.048)
    assert exp2_v['rmse_trans_m'].value == pytest.approx(0.022)
    assert paper_values('exp1')['max_theta_rad'].value == pytest.approx(math.radians(0.7))
    assert len([v for v in PAPER_VALUES if v.experiment == 'exp1']) == 6
    with pytest.raises(ConfigError):
        paper_values('exp4')
    table = comparison_table('exp2', 'velocity', 'soil', {'rmse_trans_m': 0.031,
                                                          'rmse_rot_rad': 0.05})
    assert '3.10 cm' in table and '2.2 cm (velocity)' in table
    assert 'paper: real LRU2 rover' in table
    assert display_value('max_rot_rad', math.pi) == '180.00 deg'


def test_platform_hold_damps_the_true_velocity_up_to_its_limit():
    hold = PlatformHold(1.0, 2.0, damping=1000.0, force_max=100.0, ramp=0.0)
    s = DisturbanceSchedule((hold,))
    assert s.needs_truth(1.5) and not s.needs_truth(3.5)
    slow = GroundTruth(np.array([0.0, 0.0, math.pi / 2]), np.eye(4), np.array([0.05, 0.0, 0.0]))
    # Body x is world y at theta = 90 deg: the force opposes +y motion, 1000 * 0.05 = 50 N.
    np.testing.assert_allclose(s.wrench('base', 1.5, slow), [0, -50, 0, 0, 0, 0], atol=1e-9)
    fast = GroundTruth(np.zeros(3), np.eye(4), np.array([0.3, 0.4, 0.0]))
    np.testing.assert_allclose(s.wrench('base', 1.5, fast)[:2], [-60.0, -80.0])  # clipped
    np.testing.assert_allclose(s.wrench('base', 0.5, fast), np.zeros(6))
    with pytest.raises(ConfigError, match='ground truth'):
        s.wrench('base', 1.5)
    with pytest.raises(ConfigError):
        PlatformHold(0.0, 1.0, damping=-1.0)
