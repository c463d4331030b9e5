"""The figures are written from a synthetic run log with the runner's channels."""

import numpy as np

from rover_wbc.experiments import plots
from rover_wbc.experiments.disturbance import WrenchPulse
from rover_wbc.experiments.evaluation import evaluate_platform, evaluate_task


def test_platform_scores_from_truth_and_odometry(synthetic_log):
    log = synthetic_log()
    m = evaluate_platform(log)
    assert abs(m['odom'].rmse_axes['rmse_x_m'] - 0.01) < 1e-9
    assert abs(m['truth'].rmse_axes['rmse_x_m'] - 0.011) < 1e-9
    t = evaluate_task(synthetic_log(joint=False))
    assert abs(t['truth'].rmse_trans_m - np.hypot(0.02, 0.01)) < 1e-9


def test_every_figure_is_written(tmp_path, synthetic_log):
    log = synthetic_log()
    logs = {'torque': log, 'velocity': log}
    pushes = (WrenchPulse('ee', 2.0, 1.0, (0, 10, 0), label='a'),)
    paths = [
        plots.platform_path(log, tmp_path / 'p.png'),
        plots.platform_tracking(log, tmp_path / 't.png'),
        plots.task_error_comparison(logs, tmp_path / 'e.png'),
        plots.rmse_bars('exp2', {'torque': {'rmse_trans_m': 0.05, 'rmse_rot_rad': 0.1},
                                 'velocity': {'rmse_trans_m': 0.02, 'rmse_rot_rad': 0.05}},
                        tmp_path / 'b.png'),
        plots.kinematic_parameters(logs, tmp_path / 'k.png', pushes),
        plots.arm_joints(logs, None, tmp_path / 'a.png'),
        plots.stop_convergence(log, tmp_path / 's.png'),
        plots.energy(log, tmp_path / 'v.png'),
        plots.error_norms(log, tmp_path / 'n.png', pushes),
        plots.positions(log, tmp_path / 'x.png', pushes),
        plots.paths_3d(logs, tmp_path / '3.png'),
    ]
    for p in paths:
        assert p.stat().st_size > 5000
        assert p.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
