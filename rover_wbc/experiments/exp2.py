"""Exp. 2 of the paper: 6-DOF end-effector tracking, platform torque vs velocity control.

Paper Sec. IV.C.1, Fig. 10-17: the task-space controller (eq. 37, 40, 47-53)
with the Exp. 2 gains of Table 1 (config/exp2.yaml; double-diagonalization
damping, joints 4-6 as null space) tracks a periodic Cartesian trajectory
with a 10 cm ramp in z that ends in a stop
(rover_wbc.trajectories.paper_trajectories.exp2_cartesian); after the stop
the controller regulates the final pose (Sec. III.C). The same reference is
run with platform torque control and with platform velocity control.
Scored: translational and rotational end-effector RMSE and maxima in the
tracking window (Fig. 13), and the errors at the end of the run, after the
stop (Fig. 16). Figures: errors (Fig. 12), RMSE bars (Fig. 13), v_ref, β_ref,
κ_ref against measured (Fig. 14), arm torques and joints (Fig. 15), errors
and energy function around the stop (Fig. 16-17) and the 3-D paths (Fig. 11).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rover_wbc.experiments import plots
from rover_wbc.experiments.evaluation import evaluate_task
from rover_wbc.experiments.experiment import Experiment, RunOptions, RunResult
from rover_wbc.experiments.run_log import RunLog
from rover_wbc.robot_state import RobotState
from rover_wbc.trajectories.paper_trajectories import exp2_cartesian

PERIOD = 20.0
"""Period of the x/y motion, s (peak end-effector speed 0.14 m/s, Sec. IV.C.1)."""
N_PERIODS = 2.0
"""Periods before the stop in a full run."""
RAMP_TIME = 3.0
"""Speed ramp at start and stop, s."""


def null_space_start(state: RobotState, params: dict) -> np.ndarray:
    """Return the measured angles of the null-space joints (task.null_space_joints), rad."""
    joints = params.get('task.null_space_joints', (4, 5, 6))
    return np.array([state.q[2 + int(j)] for j in joints])


def start_pose(state: RobotState, model) -> np.ndarray:
    """Return the measured end-effector pose T_odom_ee (4, 4) of ``state``."""
    model.update(state.q, state.q_dot)
    return np.array(model.T_odom_ee)


class Exp2(Experiment):
    """Periodic Cartesian tracking ending in a stop (Fig. 10-17)."""

    name = 'exp2'
    title = '6-DOF end-effector tracking, platform torque vs velocity control (Fig. 10-17)'
    config_file = 'exp2.yaml'
    default_platform_modes = ('torque', 'velocity')
    default_terrains = ('soil',)
    trajectory_start = 0.5
    settle_time = 6.0

    def default_duration(self) -> float:
        """Start hold, two periods with ramps, and the regulation after the stop, s."""
        return self.trajectory_start + N_PERIODS * PERIOD + RAMP_TIME + self.settle_time

    def make_trajectory(
        self, state: RobotState, model, params: dict, options: RunOptions, t_end: float
    ):
        """Return the periodic trajectory from the measured pose, stopping by ``t_end``."""
        span = t_end - self.trajectory_start
        ramp = min(RAMP_TIME, 0.25 * span)
        n_periods = min(N_PERIODS, (span - ramp) / PERIOD)
        return exp2_cartesian(
            start_pose(state, model),
            q_y_start=null_space_start(state, params),
            period=PERIOD,
            n_periods=n_periods,
            ramp_time=ramp,
            t0=self.trajectory_start,
            null_space_joints=tuple(params.get('task.null_space_joints', (4, 5, 6))),
        )

    def score(self, log: RunLog) -> tuple[dict, dict]:
        """End-effector metrics from ground truth and from odometry."""
        m = evaluate_task(log)
        return m['truth'].to_dict(), m['odom'].to_dict()

    def plot(self, results: list[RunResult], out_dir: Path) -> list[Path]:
        """Figs. 11-17 for the runs (one column per run where the paper compares)."""
        logs = {r.options.name: r.log for r in results}
        tag = f'{self.name}_{results[0].options.terrain}'
        out = [
            plots.task_error_comparison(logs, out_dir / f'{tag}_fig12_errors.png'),
            plots.rmse_bars(self.name, {r.options.name: r.metrics for r in results},
                            out_dir / f'{tag}_fig13_rmse.png',
                            {r.options.name: r.metrics_odometry for r in results}),
            plots.kinematic_parameters(
                logs, out_dir / f'{tag}_fig14_kinematic_parameters.png',
                title='Exp. 2: v_ref, β_ref, κ_ref and measured (cf. Fig. 14)'),
            # The null-space targets q_y of joints 4-6 are their start angles, held constant.
            plots.arm_joints(logs, {n: np.tile(lg['q'][0, 6:9], (len(lg.t), 1))
                                    for n, lg in logs.items()}, out_dir / f'{tag}_fig15_arm.png'),
            plots.paths_3d(logs, out_dir / f'{tag}_fig11_paths.png'),
        ]
        for r in results:
            run = f"{self.name}_{r.options.name.replace('/', '_').replace(' ', '_')}"
            out.append(plots.stop_convergence(r.log, out_dir / f'{run}_fig16_stop.png'))
            out.append(plots.energy(r.log, out_dir / f'{run}_fig17_energy.png'))
        return out
