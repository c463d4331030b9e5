"""Short versions of the paper's experiments: controller + MuJoCo plant in closed loop.

Each test runs an experiment for a few simulated seconds. The reference is
the full run's reference shortened so that it still ramps down and stops
before the end (so the regulation after the stop runs too); until that ramp
it is the same reference, so the short run's errors are bounded by what the
full run reached. The bounds below are therefore the full runs' maxima
(docs/experiments.md, "Results"; ground truth, default seed 0) times the
margin :data:`MARGIN`; where a full-run RMSE is the tighter statement it is
used instead, as commented.
"""

import json
import math

import pytest

from rover_wbc.experiments.__main__ import main
from rover_wbc.experiments.experiment import RunOptions
from rover_wbc.experiments.registry import get_experiment

DEG = math.pi / 180.0
MARGIN = 1.25
"""Margin on the full-run figures: 25 % for the different end of the shortened reference."""

FULL = {
    # Full runs of docs/experiments.md ("Results", 2026-12-13 10:13 UTC), ground truth,
    # default seed 0, in m and rad.
    'exp1 soil': {'max_x_m': 0.0637, 'max_y_m': 0.0187, 'max_theta_rad': 0.0556},
    'exp2 torque': {'max_trans_m': 0.1073, 'max_rot_rad': 0.3318},
    'exp2 velocity': {'max_trans_m': 0.0873, 'max_rot_rad': 0.1123},
    # Exp. 3 on soil: the whole line, and the peak end-effector error of push (a).
    'exp3 torque': {'max_trans_m': 0.400, 'max_rot_rad': 0.7054, 'peak_trans_a_m': 0.0813},
}


def _run(name, **kw):
    kw.setdefault('progress', False)
    return get_experiment(name).run(RunOptions(**kw), progress_stream=None)


@pytest.fixture(scope='module')
def exp1_soil():
    return _run('exp1', platform_mode='torque', terrain='soil', duration=10.0)


@pytest.fixture(scope='module')
def exp2_runs():
    return {mode: _run('exp2', platform_mode=mode, terrain='soil', duration=10.0)
            for mode in ('torque', 'velocity')}


@pytest.fixture(scope='module')
def exp3_torque():
    return _run('exp3', platform_mode='torque', terrain='soil', duration=10.0)


def test_exp1_platform_tracks_the_sinusoid_on_soil(exp1_soil):
    m = exp1_soil.metrics
    full = FULL['exp1 soil']
    for axis in ('x_m', 'y_m', 'theta_rad'):
        assert m[f'max_{axis}'] < MARGIN * full[f'max_{axis}'], axis
        assert m[f'rmse_{axis}'] <= m[f'max_{axis}']
    # It really drove: the reference, shortened to stop at 7 s, covers 0.05 m/s * (6.5 s -
    # 2 s ramp) = 0.225 m; the platform gets within the tracking error of its end.
    assert exp1_soil.log['xi_true'][-1, 0] > 0.225 - MARGIN * full['max_x_m']
    # The controller only sees odometry; over this short drive on soil odometry and
    # ground truth differ by less than 2 cm in x.
    assert abs(m['rmse_x_m'] - exp1_soil.metrics_odometry['rmse_x_m']) < 0.02


@pytest.mark.parametrize('mode', ['torque', 'velocity'])
def test_exp2_tracks_and_regulates_after_the_stop(exp2_runs, mode):
    r = exp2_runs[mode]
    m = r.metrics
    phases = set(r.log['phase'].tolist())
    assert phases >= {1.0, 2.0}, f'expected tracking (1) then regulation (2), got {phases}'
    full = FULL[f'exp2 {mode}']
    assert m['max_trans_m'] < MARGIN * full['max_trans_m']
    assert m['max_rot_rad'] < MARGIN * full['max_rot_rad']


def test_exp3_end_effector_yields_to_a_push_and_recovers(exp3_torque):
    pushes = exp3_torque.extra['pushes']
    assert set(pushes) == {'a', 'b'}  # (a) 4-6 s while tracking, (b) 8-10 s after the stop
    full = FULL['exp3 torque']
    m = exp3_torque.metrics
    assert m['max_trans_m'] < MARGIN * full['max_trans_m']
    a = pushes['a']
    # The end effector gives way to the 25 N push (K_trans = 525 N/m: 4.8 cm if the arm
    # alone yielded), at most as far as in the full run (+ MARGIN).
    assert 0.01 < a['peak_trans_m'] < MARGIN * full['peak_trans_a_m']
    assert m['max_rot_rad'] < MARGIN * full['max_rot_rad']


def test_cli_writes_json_with_the_required_keys_and_figures(tmp_path, capsys):
    json_path = tmp_path / 'exp1.json'
    rc = main(['exp1', '--terrain', 'rigid', '--duration', '3', '--json', str(json_path),
               '--plots', str(tmp_path / 'plots'), '--quiet'])
    assert rc == 0
    doc = json.loads(json_path.read_text())
    assert doc['experiment'] == 'exp1'
    assert doc['platform_mode'] == 'torque'
    assert doc['terrain'] == 'rigid'
    for key in ('rmse_trans_m', 'rmse_rot_rad', 'max_trans_m', 'max_rot_rad', 'final_trans_m',
                'final_rot_rad', 'rmse_x_m', 'rmse_y_m', 'rmse_theta_rad'):
        assert math.isfinite(doc['metrics'][key]), key
        assert math.isfinite(doc['metrics_odometry'][key]), key
    assert doc['controller_parameters']['joint.k'][0] == 1500.0  # Table 1, Exp. 1
    assert sorted(p.name for p in (tmp_path / 'plots').iterdir()) == [
        'exp1_torque_rigid_fig7_path.png', 'exp1_torque_rigid_fig9_tracking.png']
    out = capsys.readouterr().out
    assert 'sim truth' in out and 'paper: real LRU2 rover' in out  # the side-by-side table
    assert main(['table', str(json_path)]) == 0
    assert '| exp1 | torque | rigid | 3.0 s | - |' in capsys.readouterr().out


def test_cli_refuses_bad_input(tmp_path, capsys):
    assert main(['exp2', '--duration', '0.5', '--quiet', '--no-plots',
                 '--json', str(tmp_path / 'x.json')]) == 2
    assert 'too short' in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(['exp1', '--terrain', 'ice'])
    assert main(['exp1', '--set', 'joint.zeta=-1', '--duration', '2', '--quiet',
                 '--no-plots', '--json', str(tmp_path / 'y.json')]) == 2
