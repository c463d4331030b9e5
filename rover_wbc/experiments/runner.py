"""Closed loop of the whole-body controller and a simulated plant, in one process, no ROS.

Every control period (1 ms by default, the paper's 1 kHz) the runner

1. reads the measured state (what the controller sees: wheel odometry and
   joint encoders, with noise) and the ground truth (what is scored),
2. calls :meth:`WholeBodyController.step`,
3. applies the command and the scheduled external wrenches to the plant,
4. records one sample (:class:`~rover_wbc.experiments.run_log.RunLog`),
5. advances the plant by one period.

It runs as fast as the computer allows (no pacing) and reports progress on
stderr (:class:`~rover_wbc.experiments.progress.ProgressDisplay`).
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses
import math
import sys
import time

import numpy as np

from rover_wbc.exceptions import ConfigError
from rover_wbc.experiments.disturbance import DisturbanceSchedule
from rover_wbc.experiments.experiment_plant import ExperimentPlant
from rover_wbc.experiments.progress import ProgressDisplay
from rover_wbc.experiments.run_log import Recorder, RunLog
from rover_wbc.robot_state import Phase

PHASE_CODES = {Phase.HOLD: 0, Phase.TRACKING: 1, Phase.REGULATION: 2, Phase.STOPPED: 3}
"""Integer code of each controller phase in the ``phase`` channel."""


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """What one closed-loop run does.

    Attributes:
        label: Name shown in the progress display.
        make_trajectory: Called with the measured state after the plant's reset
            (a :class:`~rover_wbc.robot_state.RobotState`); returns the
            TaskTrajectory or JointTrajectory (rover_wbc.trajectories) to track,
            in the odom frame, timed in the run's clock and starting at
            ``trajectory_start``.
        duration: Simulated duration, s.
        trajectory_start: Time the trajectory is handed to the controller, s
            (before it the controller holds the initial pose).
        disturbances: External pushes.
        record_every: Record every n-th control period (1: every period).
    """

    label: str
    make_trajectory: Callable
    duration: float
    trajectory_start: float = 0.0
    disturbances: DisturbanceSchedule = DisturbanceSchedule()
    record_every: int = 1

    def __post_init__(self) -> None:
        """Validate the times."""
        if not callable(self.make_trajectory):
            raise ConfigError('RunSpec.make_trajectory: expected a callable(state) -> trajectory')
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ConfigError(f'RunSpec.duration must be > 0 s, got {self.duration}')
        if not (math.isfinite(self.trajectory_start) and 0.0 <= self.trajectory_start
                < self.duration):
            raise ConfigError(
                f'RunSpec.trajectory_start must be in [0, duration={self.duration}) s, '
                f'got {self.trajectory_start}'
            )
        if int(self.record_every) != self.record_every or self.record_every < 1:
            raise ConfigError(f'RunSpec.record_every: expected an integer >= 1, got '
                              f'{self.record_every!r}')


class ClosedLoopRunner:
    """Runs a controller against an :class:`ExperimentPlant`.

    Args:
        controller: A :class:`rover_wbc.whole_body_controller.WholeBodyController`
            (anything with ``reset``, ``set_trajectory`` and ``step``).
        plant: The simulated rover.
        progress_stream: Where the progress line goes (default stderr; None: silent).
    """

    def __init__(self, controller, plant: ExperimentPlant, progress_stream=sys.stderr) -> None:
        if not isinstance(plant, ExperimentPlant):
            raise ConfigError(f'plant: expected an ExperimentPlant, got {type(plant).__name__}')
        self._controller = controller
        self._plant = plant
        self._stream = progress_stream

    def run(self, spec: RunSpec) -> RunLog:
        """Run ``spec`` and return the recorded samples.

        The returned log has these channels (N samples; odom = the
        controller's odometry frame, world = the simulator's; they coincide at
        t = 0): ``q`` (N, 9) measured coordinates; ``xi_true`` (N, 3) true
        platform pose; ``v_body_true`` (N, 3); ``T_world_ee_true`` (N, 4, 4);
        ``T_odom_ee`` and ``T_odom_ee_des`` (N, 4, 4) the controller's
        measured and desired end-effector poses; ``q_des`` (N, 9) the
        sampled reference of a joint trajectory (NaN for a task trajectory);
        ``x_tilde`` (N, 6), ``q_tilde`` (N, 9), ``s`` (N, 7), ``tau`` (N, 7);
        ``V``, ``V_kin``, ``V_pot``, ``V_ns``; ``beta_ref``, ``kappa_ref``,
        ``v_ref``, ``beta``, ``kappa``, ``v``, ``tau_wgc``; ``phase`` (codes
        of :data:`PHASE_CODES`); ``saturated`` (N, 5: torque, v_ref, kappa,
        steering rate, singular); commands ``arm_torques`` (N, 6),
        ``wheel_torques``, ``wheel_rates_cmd``, ``steering_cmd`` (N, 4);
        measurements ``steering``, ``wheel_rates`` (N, 4), ``arm_efforts``
        (N, 6); ``wrench_base``, ``wrench_ee`` (N, 6); ``step_time`` (N,)
        controller step wall time in s.
        """
        plant, ctrl = self._plant, self._controller
        dt = plant.dt
        n_steps = int(round(spec.duration / dt))
        k_start = int(round(spec.trajectory_start / dt))
        recorder = Recorder(n_steps // spec.record_every + 1)
        progress = ProgressDisplay(spec.label, spec.duration, self._stream)
        nan9 = np.full(9, np.nan)
        pushes = bool(spec.disturbances.pulses)
        w_base = np.zeros(6)
        w_ee = np.zeros(6)

        state = plant.reset()
        ctrl.reset(state)
        trajectory = spec.make_trajectory(state)
        joint_traj = hasattr(trajectory.sample(trajectory.start_time), 'q')
        for k in range(n_steps + 1):
            if k == k_start:
                ctrl.set_trajectory(trajectory)
            t0 = time.perf_counter()
            command, diag = ctrl.step(state)
            step_time = time.perf_counter() - t0
            plant.apply(command)
            t = plant.time
            if pushes:
                sched = spec.disturbances
                truth_now = plant.truth() if sched.needs_truth(t) else None
                w_base = sched.wrench('base', t, truth_now)
                w_ee = sched.wrench('ee', t, truth_now)
                plant.set_wrench('base', w_base)
                plant.set_wrench('ee', w_ee)
            if k % spec.record_every == 0:
                truth = plant.truth()
                q_des = trajectory.sample(t).q if joint_traj and k >= k_start else nan9
                recorder.record(
                    t,
                    q=state.q,
                    xi_true=truth.xi_world_base,
                    v_body_true=truth.v_body_base,
                    T_world_ee_true=truth.T_world_ee,
                    T_odom_ee=diag.T_odom_ee,
                    T_odom_ee_des=diag.T_odom_ee_des,
                    q_des=q_des,
                    x_tilde=diag.x_tilde,
                    q_tilde=diag.q_tilde,
                    s=diag.s,
                    tau=diag.tau,
                    V=diag.V,
                    V_kin=diag.V_kin,
                    V_pot=diag.V_pot,
                    V_ns=diag.V_ns,
                    beta_ref=diag.beta_ref,
                    kappa_ref=diag.kappa_ref,
                    v_ref=diag.v_ref,
                    beta=diag.beta,
                    kappa=diag.kappa,
                    v=diag.v,
                    tau_wgc=diag.tau_wgc,
                    phase=PHASE_CODES[diag.phase],
                    saturated=(diag.saturated_torque, diag.saturated_v_ref,
                               diag.saturated_kappa, diag.saturated_steering_rate,
                               diag.singular),
                    arm_torques=command.arm_torques,
                    wheel_torques=command.wheel_torques,
                    wheel_rates_cmd=command.wheel_rates,
                    steering_cmd=command.steering_angles,
                    steering=state.steering_angles,
                    wheel_rates=state.wheel_rates,
                    arm_efforts=state.arm_efforts,
                    wrench_base=w_base,
                    wrench_ee=w_ee,
                    step_time=step_time,
                )
            if k == n_steps:
                break
            plant.step()
            state = plant.measure()
            if k % 50 == 0:
                progress.update(plant.time)
        wall = progress.close(plant.time)
        meta = {
            'label': spec.label,
            'duration_s': spec.duration,
            'dt_s': dt,
            'trajectory_start_s': spec.trajectory_start,
            'trajectory_end_s': float(trajectory.end_time),
            'wall_time_s': wall,
            'real_time_factor': spec.duration / wall if wall > 0 else float('inf'),
        }
        meta.update(plant.describe())
        return recorder.finish(meta)
