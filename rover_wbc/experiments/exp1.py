"""Exp. 1 of the paper: platform-only joint-space tracking of a sinusoid at 0.05 m/s.

Paper Sec. IV.B.1, Fig. 7-9, Table 2: the joint-space controller (eq. 10-11
with the analytic platform solution, eq. 59-61) with the Exp. 1 gains of
Table 1 (Ω = 0.1 1/s, K = 1500 N/m and 150 Nm/rad, ζ = 0.5, scalar damping
with m = 42 kg: config/exp1.yaml) drives the platform along a sinusoidal path
(rover_wbc.trajectories.paper_trajectories.exp1_platform_sinusoid); the arm
holds its joints. The paper drove on volcanic soil with platform torque
control; here the run is repeated on the 'rigid' and the 'soil' presets.
Scored: RMSE and maximum error of x, y and θ (Table 2) from the simulator's
ground truth, and the same from wheel odometry (what the paper measured).
"""

from __future__ import annotations

from pathlib import Path

from rover_wbc.experiments import plots
from rover_wbc.experiments.evaluation import (
    evaluate_platform,
    evaluate_task,
    has_joint_reference,
)
from rover_wbc.experiments.experiment import Experiment, RunOptions, RunResult
from rover_wbc.experiments.run_log import RunLog
from rover_wbc.robot_state import RobotState
from rover_wbc.trajectories.paper_trajectories import exp1_platform_sinusoid

SPEED = 0.05
"""Reference speed along x, m/s (Sec. IV.B.1)."""
DISTANCE = 4.0
"""Distance driven in a full run, m (two 2 m wavelengths of the sinusoid)."""
RAMP_TIME = 2.0
"""Speed ramp at start and stop, s."""


class Exp1(Experiment):
    """Platform sinusoid, joint space (Fig. 7, 9; Table 2)."""

    name = 'exp1'
    title = 'platform-only joint-space tracking of a sinusoid at 0.05 m/s (Fig. 7, Table 2)'
    config_file = 'exp1.yaml'
    default_platform_modes = ('torque',)
    default_terrains = ('rigid', 'soil')
    trajectory_start = 0.5
    settle_time = 5.0

    def default_duration(self) -> float:
        """Start hold, 4 m at 0.05 m/s with ramps, and the settling time, s."""
        return self.trajectory_start + DISTANCE / SPEED + RAMP_TIME + self.settle_time

    def make_trajectory(
        self, state: RobotState, model, params: dict, options: RunOptions, t_end: float
    ):
        """Return the sinusoid from the measured pose, shortened to stop by ``t_end``."""
        span = t_end - self.trajectory_start
        ramp = min(RAMP_TIME, span / 3.0)
        distance = min(DISTANCE, SPEED * (span - ramp))
        return exp1_platform_sinusoid(
            state.q, speed=SPEED, distance=distance, ramp_time=ramp, t0=self.trajectory_start
        )

    def score(self, log: RunLog) -> tuple[dict, dict]:
        """Platform metrics (Table 2); task metrics when a task trajectory file was tracked."""
        if has_joint_reference(log):
            m = evaluate_platform(log)
        else:
            m = evaluate_task(log)
        return m['truth'].to_dict(), m['odom'].to_dict()

    def plot(self, results: list[RunResult], out_dir: Path) -> list[Path]:
        """Fig. 7 (path) and Fig. 9 (coordinates and errors) per run."""
        out = []
        for r in results:
            tag = f'{self.name}_{r.options.platform_mode}_{r.options.terrain}'
            if has_joint_reference(r.log):
                out.append(plots.platform_path(r.log, out_dir / f'{tag}_fig7_path.png'))
                out.append(plots.platform_tracking(r.log, out_dir / f'{tag}_fig9_tracking.png'))
            else:
                out.append(plots.error_norms(r.log, out_dir / f'{tag}_errors.png'))
        return out
