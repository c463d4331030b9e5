"""Exp. 3 of the paper: a line at −5 cm/s with pushes on the end effector and the platform.

Paper Sec. IV.C.2, Fig. 18-21: the task-space controller with the softer
Exp. 3 gains of Table 1 (config/exp3.yaml) and platform torque control
tracks a straight line of the end effector at ẋ_des = −5 cm/s
(rover_wbc.trajectories.paper_trajectories.exp3_line) while an operator
pushes the end effector in different directions ((a)-(c)), pushes the
platform along its path ((d)), holds the platform still ((e), the paper's "operator
manually stops the platform") and releases everything at t = 26 s. The
paper's pushes are manual and unmeasured; :data:`PUSHES` is this project's
schedule in the same spirit (forces chosen to move the end effector a few
centimetres against K_trans = 525 N/m).

Scored: end-effector RMSE and maximum error over the run (pushes included),
the final error, and per push (:meth:`Exp3.extra_metrics`): the peak
end-effector error during the push, the error 3 s after it, and the
platform's displacement along the push force (how far the platform yields).
Figures: error norms (Fig. 20), kinematic parameters (Fig. 21) and the
positions of platform and end effector (Fig. 19), with the pushes shaded.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rover_wbc.experiments import plots
from rover_wbc.experiments.disturbance import DisturbanceSchedule, PlatformHold, WrenchPulse
from rover_wbc.experiments.evaluation import evaluate_task, task_errors
from rover_wbc.experiments.exp2 import null_space_start, start_pose
from rover_wbc.experiments.experiment import Experiment, RunOptions, RunResult
from rover_wbc.experiments.run_log import RunLog
from rover_wbc.robot_state import RobotState
from rover_wbc.trajectories.paper_trajectories import exp3_line

VELOCITY = -0.05
"""End-effector speed along odom x, m/s (Sec. IV.C.2)."""
LINE_DURATION = 40.0
"""Duration of the line in a full run, s (ramps included)."""
RAMP_TIME = 2.0
"""Speed ramp at start and stop, s."""
RECOVERY_DELAY = 3.0
"""Time after a push at which the recovered error is read, s."""

PUSHES = (
    WrenchPulse('ee', 4.0, 2.0, (0.0, 25.0, 0.0), label='a'),
    WrenchPulse('ee', 8.0, 2.0, (0.0, -25.0, 0.0), label='b'),
    WrenchPulse('ee', 12.0, 2.0, (0.0, 0.0, -20.0), label='c'),
    WrenchPulse('base', 16.0, 2.5, (-80.0, 0.0, 0.0), label='d'),
    PlatformHold(20.0, 6.0, damping=3000.0, force_max=250.0, ramp=0.5, label='e'),
)
"""The pushes: (a)-(c) on the end effector (N, world axes), (d) a push on the platform
along its direction of travel (−x; a lateral push would only load the wheels' side
friction, the wheels do not roll sideways), (e) the platform held still (a 3000 N s/m
damper, at most 250 N) until the release at 26 s."""


class Exp3(Experiment):
    """Line tracking with physical contact (Fig. 18-21)."""

    name = 'exp3'
    title = 'line at -5 cm/s with pushes on end effector and platform (Fig. 18-21)'
    config_file = 'exp3.yaml'
    default_platform_modes = ('torque',)
    default_terrains = ('soil',)
    trajectory_start = 0.5
    settle_time = 5.0

    def default_duration(self) -> float:
        """Start hold, the 40 s line and the settling time, s."""
        return self.trajectory_start + LINE_DURATION + self.settle_time

    def make_trajectory(
        self, state: RobotState, model, params: dict, options: RunOptions, t_end: float
    ):
        """Return the line from the measured pose, stopping by ``t_end``."""
        duration = min(LINE_DURATION, t_end - self.trajectory_start)
        return exp3_line(
            start_pose(state, model),
            q_y_start=null_space_start(state, params),
            velocity=VELOCITY,
            duration=duration,
            ramp_time=min(RAMP_TIME, 0.25 * duration),
            t0=self.trajectory_start,
            null_space_joints=tuple(params.get('task.null_space_joints', (4, 5, 6))),
        )

    def disturbances(self, options: RunOptions) -> DisturbanceSchedule:
        """Return the pushes of :data:`PUSHES` that end within the run."""
        duration = self.duration_of(options)
        return DisturbanceSchedule(tuple(p for p in PUSHES if p.t_end <= duration))

    def score(self, log: RunLog) -> tuple[dict, dict]:
        """End-effector metrics over the whole line (pushes included)."""
        m = evaluate_task(log)
        return m['truth'].to_dict(), m['odom'].to_dict()

    def extra_metrics(self, log: RunLog, options: RunOptions) -> dict:
        """Per push: peak error, error after recovery, platform yield (m, rad, m/s)."""
        e = task_errors(log, 'truth')
        xi = log['xi_true']
        out = {}
        for p in self.disturbances(options).pulses:
            during = log.between(p.t_start, p.t_end)
            if not during.any():
                continue
            k0 = int(np.flatnonzero(during)[0])
            f_hat = p.direction_world
            shift = (xi[during, :2] - xi[k0, :2]) @ f_hat[:2]
            t_rec = p.t_end + RECOVERY_DELAY
            k_rec = int(np.searchsorted(log.t, t_rec))
            out[p.label] = {
                'target': p.target,
                'kind': type(p).__name__,
                'peak_abs_force_world_n': np.abs(log['wrench_base' if p.target == 'base'
                                            else 'wrench_ee'][during, :3]).max(axis=0).tolist(),
                't_start_s': p.t_start,
                't_end_s': p.t_end,
                'peak_trans_m': float(np.max(e.trans_norm[during])),
                'peak_rot_rad': float(np.max(e.rot_norm[during])),
                'recovered_trans_m': (float(e.trans_norm[k_rec]) if k_rec < len(log.t)
                                      else None),
                'platform_shift_along_force_m': float(np.max(shift)) if shift.size else 0.0,
                'platform_travel_m': float(np.linalg.norm(xi[during, :2][-1] - xi[k0, :2])),
                'platform_mean_speed_mps': float(np.mean(np.abs(log['v'][during]))),
            }
        return {'pushes': out}

    def plot(self, results: list[RunResult], out_dir: Path) -> list[Path]:
        """Figs. 19-21 per run, pushes shaded (orange: end effector, violet: platform)."""
        out = []
        for r in results:
            tag = f'{self.name}_{r.options.name}'.replace('/', '_').replace(' ', '_')
            pushes = self.disturbances(r.options).pulses
            out.append(plots.error_norms(r.log, out_dir / f'{tag}_fig20_error_norms.png', pushes,
                                         title=f'Exp. 3 ({r.options.name}): error norms '
                                               '(cf. Fig. 20)'))
            out.append(plots.kinematic_parameters(
                {r.options.name: r.log}, out_dir / f'{tag}_fig21_kinematic_parameters.png',
                pushes, title='Exp. 3: kinematic parameters (cf. Fig. 21)'))
            out.append(plots.positions(r.log, out_dir / f'{tag}_fig19_positions.png', pushes))
        return out
