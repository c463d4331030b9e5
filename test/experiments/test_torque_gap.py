"""The torque-gap study's bookkeeping (ratios, goal, yield table), from given results."""

from rover_wbc.experiments.experiment import RunOptions, RunResult
from rover_wbc.experiments.torque_gap import OBSERVER, format_study, public, run_study, variants


def _result(log, experiment, options, rmse_trans, rmse_rot, pushes=None):
    m = {'rmse_trans_m': rmse_trans, 'rmse_rot_rad': rmse_rot, 'max_trans_m': 2 * rmse_trans,
         'final_trans_m': 0.01, 'max_rot_rad': 0.1, 'final_rot_rad': 0.01}
    return RunResult(experiment, options, log, m, dict(m),
                     {'pushes': pushes or {}}, {})


def test_ratios_goal_and_yield_from_reused_results(synthetic_log):
    log = synthetic_log(n=20)
    base = RunOptions(terrain='soil', duration=10.0)
    v = variants(base)
    assert v['torque+observer'].config_overrides == OBSERVER
    assert v['velocity'].platform_mode == 'velocity'
    push = {'platform_shift_along_force_m': 0.03, 'platform_mean_speed_mps': 0.02,
            'peak_trans_m': 0.05, 'recovered_trans_m': 0.02}
    reuse = {
        'torque': _result(log, 'exp2', v['torque'], 0.044, 0.10),
        'torque+observer': _result(log, 'exp2', v['torque+observer'], 0.025, 0.05),
        'velocity': _result(log, 'exp2', v['velocity'], 0.020, 0.05),
        'exp3 torque': _result(log, 'exp3', base, 0.02, 0.1, {'d': push, 'e': push}),
        'exp3 torque+observer': _result(log, 'exp3', base, 0.02, 0.1, {'d': push}),
    }
    doc = run_study(base, base, reuse=reuse)
    r = doc['ratios_to_velocity']
    assert abs(r['torque']['rmse_trans_m'] - 2.2) < 1e-12
    assert abs(r['torque+observer']['rmse_trans_m'] - 1.25) < 1e-12
    assert doc['goal_met'] == {'torque': False, 'torque+observer': True}
    assert set(doc['exp3_platform_yield']['torque']) == {'d', 'e'}
    text = format_study(doc)
    assert 'torque+observer: translational and rotational RMSE within 1.3 x velocity mode: yes' \
        in text
    assert '3.00 cm' in text  # the platform shift of push (d)
    assert '_results' not in public(doc)
