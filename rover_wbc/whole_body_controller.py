"""The whole-body controller: phases, trajectories, modes and safety around the control laws.

:class:`WholeBodyController` is what the ROS node, the simulator loop and the
experiments call once per cycle. It owns one
:class:`~rover_wbc.controllers.context.ControllerContext` and the laws of
:mod:`rover_wbc.controllers`, and switches between them by phase:

=============  ==============================================================
Phase          Law
=============  ==============================================================
HOLD           Task mode: impedance regulation (v_ref = 0, ϕ_ref locked) of the
               held pose. Joint mode: eq. 10-11 with ϕ_ref locked.
TRACKING       Task mode: :class:`~rover_wbc.controllers.TaskSpaceTracking`
               (eq. 37-54). Joint mode: :class:`~rover_wbc.controllers.JointSpaceTracking`.
REGULATION     Entered automatically when the reference reports ``stopped``
               (and the trajectory's ``hold_final`` is set; otherwise HOLD).
               Task mode: :class:`~rover_wbc.controllers.TaskSpaceRegulation`
               (Section III.C, ``regulation.variant``). Joint mode: ϕ_ref locked.
STOPPED        :class:`~rover_wbc.controllers.SafeStop` (drives zero, steering
               holding, arm gravity-compensated and damped). Left only by
               :meth:`WholeBodyController.reset`.
=============  ==============================================================

Safety: :meth:`step` rejects a non-RobotState (RobotState itself rejects
non-finite values with NonFiniteError). If a law fails (singular model,
non-finite intermediate result) the controller latches STOPPED with the
reason in ``diagnostics.fault`` and returns the safe-stop command: a
non-finite or unlimited command is never returned.
"""

from __future__ import annotations

import math

import numpy as np

from rover_wbc.controller_config import ControllerConfig
from rover_wbc.controller_diagnostics import ControllerDiagnostics
from rover_wbc.controllers.context import ControllerContext, steering_parameters_from_angles
from rover_wbc.controllers.joint_space_tracking import JointSpaceTracking
from rover_wbc.controllers.regulation import TaskSpaceRegulation
from rover_wbc.controllers.safe_stop import SafeStop, safe_stop_command, stop_diagnostics
from rover_wbc.controllers.task_space_tracking import TaskSpaceTracking
from rover_wbc.exceptions import (
    ConfigError,
    InfeasibleError,
    RoverWbcError,
    ShapeError,
    TrajectoryError,
)
from rover_wbc.robot_state import ControlMode, Phase, PlatformMode, RobotState, WholeBodyCommand
from rover_wbc.steering_kinematics import SteeringKinematics
from rover_wbc.trajectories import JointReference, JointTrajectory, TaskReference, TaskTrajectory
from rover_wbc.whole_body_model import WholeBodyModel


def _command_is_finite(cmd: WholeBodyCommand) -> bool:
    # A sum of floats is finite only if every term is (an overflow of finite terms is
    # checked entry by entry).
    values = np.concatenate((
        cmd.steering_angles, cmd.steering_rates, cmd.wheel_torques, cmd.wheel_rates,
        cmd.arm_torques,
    ))
    return math.isfinite(sum(values.tolist())) or bool(np.isfinite(values).all())


class WholeBodyController:
    """Passivity-based whole-body controller of the rover (Lakatos et al., Sections II-III).

    Args:
        model: The whole-body model.
        config: Controller configuration; ``ControllerConfig.default()`` if None.
        steering: Steering kinematics; built from the model's geometry if None.

    Typical use::

        ctrl = WholeBodyController(model, config)
        ctrl.reset(state)                    # hold the measured pose
        ctrl.set_trajectory(traj)            # TaskTrajectory (task) / JointTrajectory (joint)
        command, diagnostics = ctrl.step(state)   # once per cycle
    """

    def __init__(
        self,
        model: WholeBodyModel,
        config: ControllerConfig | None = None,
        steering: SteeringKinematics | None = None,
    ) -> None:
        """Build the laws; see the class docstring."""
        if config is None:
            config = ControllerConfig.default()
        self._ctx = ControllerContext(model, config, steering)
        ctx = self._ctx
        self._joint = JointSpaceTracking(ctx)
        self._task = TaskSpaceTracking(ctx)
        self._regulation = TaskSpaceRegulation(ctx)
        self._hold_law = TaskSpaceRegulation(ctx, 'impedance')
        self._stop_law = SafeStop(ctx)
        self._phase = Phase.HOLD
        self._initialized = False
        self._trajectory = None
        self._time_offset = 0.0
        self._hold_ref = None
        self._paused = None
        self._pending_config = None
        self._pending_mode = None
        self._last_ref = None
        self._last_diag = None
        self._fault = ''

    # ------------------------------------------------------------------ properties

    @property
    def config(self) -> ControllerConfig:
        """The configuration in effect (a pending one applies at the next step)."""
        return self._ctx.config

    @property
    def model(self) -> WholeBodyModel:
        """The whole-body model."""
        return self._ctx.model

    @property
    def steering(self) -> SteeringKinematics:
        """The steering kinematics."""
        return self._ctx.steering

    @property
    def context(self) -> ControllerContext:
        """The state shared by the laws (for inspection and tests)."""
        return self._ctx

    @property
    def phase(self) -> Phase:
        """The current phase."""
        return self._phase

    @property
    def platform_mode(self) -> PlatformMode:
        """The platform mode in effect."""
        return self._ctx.platform_mode

    @property
    def fault(self) -> str:
        """Why the controller stopped ('' if it did not)."""
        return self._fault

    @property
    def trajectory(self):
        """The active trajectory, or None."""
        return self._trajectory

    @property
    def current_reference(self):
        """The last reference used (TaskReference / JointReference), or None before a step.

        A new trajectory should start here to avoid a jump, e.g.
        ``traj.starting_from(ctrl.current_reference)`` (trajectories module).
        """
        return self._last_ref

    @property
    def last_diagnostics(self) -> ControllerDiagnostics | None:
        """Diagnostics of the last step, or None."""
        return self._last_diag

    # ------------------------------------------------------------------ commands

    def reset(self, state: RobotState) -> None:
        """Start (again) by holding the measured pose; clears trajectory, stop and fault.

        The steering parameters start from the measured steering angles, the
        wheel-flip hysteresis from the measured angles, the τ_wgc model from zero.

        Raises:
            ShapeError: If ``state`` is not a RobotState.
        """
        self._check_state(state)
        self._reset(state, keep_trajectory=False)

    def _reset(self, state: RobotState, keep_trajectory: bool) -> None:
        ctx = self._ctx
        if self._pending_config is not None:
            ctx.apply_config(self._pending_config)
            ctx.platform_mode = self._pending_config.platform_mode
            self._pending_config = None
        if self._pending_mode is not None:
            ctx.platform_mode = self._pending_mode
            self._pending_mode = None
        beta, kappa = steering_parameters_from_angles(ctx.steering, state.steering_angles)
        ctx.resolver.reset(beta, kappa)
        ctx.beta_meas, ctx.kappa_meas = beta, kappa
        ctx.set_previous_angles(state.steering_angles)
        ctx.wgc.reset()
        ctx.last_stamp = None
        ctx.invalidate_damping()
        ctx.model.update(state.q, state.q_dot)
        self._hold_ref = self._at_rest_reference(state.stamp)
        self._last_ref = self._hold_ref
        ctx.null_space_target = np.array(ctx.model.q[ctx.ns_q])
        self._fault = ''
        self._stop_law.fault = ''
        self._paused = None
        self._initialized = True
        if keep_trajectory and self._trajectory is not None:
            self._phase = Phase.TRACKING
        else:
            self._trajectory = None
            self._phase = Phase.HOLD

    def _at_rest_reference(self, t: float):
        ctx = self._ctx
        if ctx.config.control_mode is ControlMode.TASK:
            return TaskReference.at_rest(t, ctx.model.T_odom_ee, q_y=ctx.model.q[ctx.ns_q])
        return JointReference.at_rest(t, ctx.model.q)

    def set_trajectory(self, trajectory, start_time: float | None = None) -> None:
        """Track ``trajectory`` from the next step on.

        Args:
            trajectory: A TaskTrajectory in task mode, a JointTrajectory in
                joint mode; sampled at the state's stamp.
            start_time: If given, the trajectory is re-timed to start then
                (``trajectory.shifted(start_time)``), s.

        To start without a jump, build it from :attr:`current_reference`.

        Raises:
            TrajectoryError: Wrong trajectory type for the control mode, or
                null-space joints that differ from the configuration.
            InfeasibleError: The controller is stopped (call :meth:`reset`).
        """
        ctx = self._ctx
        if self._phase is Phase.STOPPED:
            raise InfeasibleError(
                'controller is stopped; call reset(state) before a new trajectory'
            )
        mode = ctx.config.control_mode
        if mode is ControlMode.TASK:
            if not isinstance(trajectory, TaskTrajectory):
                raise TrajectoryError(
                    f'task control mode needs a TaskTrajectory, got {type(trajectory).__name__}'
                )
            if trajectory.has_null_space and (
                tuple(trajectory.null_space_joints) != ctx.ns_joints
            ):
                raise TrajectoryError(
                    f'trajectory null-space joints {tuple(trajectory.null_space_joints)} differ '
                    f'from task.null_space_joints {ctx.ns_joints}'
                )
        elif not isinstance(trajectory, JointTrajectory):
            raise TrajectoryError(
                f'joint control mode needs a JointTrajectory, got {type(trajectory).__name__}'
            )
        if start_time is not None:
            start_time = float(start_time)
            if not math.isfinite(start_time):
                raise TrajectoryError(f'start_time: must be finite, got {start_time!r}')
            trajectory = trajectory.shifted(start_time)
        if mode is ControlMode.TASK and self._last_ref is not None:
            if getattr(self._last_ref, 'q_y', None) is not None:
                ctx.null_space_target = np.array(self._last_ref.q_y)
        self._trajectory = trajectory
        self._time_offset = 0.0
        self._paused = None
        if self._initialized:
            self._phase = Phase.TRACKING
        ctx.invalidate_damping()

    def hold(self) -> None:
        """Hold the current reference pose (impedance, steering locked); :meth:`resume` continues.

        Raises:
            InfeasibleError: The controller is stopped.
        """
        if self._phase is Phase.STOPPED:
            raise InfeasibleError('controller is stopped; call reset(state) first')
        if self._phase is Phase.HOLD:
            return
        ref = self._last_ref
        if ref is not None:
            if isinstance(ref, TaskReference):
                self._hold_ref = TaskReference.at_rest(ref.t, ref.T_odom_ee, q_y=ref.q_y)
            else:
                self._hold_ref = JointReference.at_rest(ref.t, ref.q)
        if self._trajectory is not None:
            self._paused = (self._trajectory, self._phase, self._ctx.last_stamp)
        self._phase = Phase.HOLD
        self._ctx.invalidate_damping()

    def resume(self) -> None:
        """Continue the trajectory interrupted by :meth:`hold`, shifted by the hold's duration.

        Raises:
            InfeasibleError: Nothing to resume (no hold, or stopped).
        """
        if self._phase is not Phase.HOLD or self._paused is None:
            raise InfeasibleError('resume: no trajectory was interrupted by hold()')
        traj, phase, t_pause = self._paused
        now = self._ctx.last_stamp
        if t_pause is not None and now is not None:
            self._time_offset += now - t_pause
        self._trajectory = traj
        self._phase = phase
        self._paused = None
        self._ctx.invalidate_damping()

    def stop(self, reason: str = 'stop requested') -> None:
        """Safe stop (latched until :meth:`reset`): drives zero, steering holds, arm damped."""
        self._phase = Phase.STOPPED
        self._trajectory = None
        self._paused = None
        self._fault = str(reason)
        self._stop_law.fault = self._fault
        self._ctx.wgc.reset()

    def _switch_is_safe(self) -> tuple[bool, str]:
        if self._phase is Phase.STOPPED or self._last_diag is None:
            return True, ''
        d = self._last_diag
        vmax = self._ctx.config.limits.mode_switch_v_max
        if abs(d.v) > vmax or abs(d.v_ref) > vmax:
            return False, (
                f'platform mode switch refused: |v| = {abs(d.v):.3f} m/s, |v_ref| = '
                f'{abs(d.v_ref):.3f} m/s, limit limits.mode_switch_v_max = {vmax} m/s'
            )
        return True, ''

    def set_platform_mode(self, mode) -> None:
        """Switch torque ↔ velocity drives at the next cycle boundary (only when safe).

        Safe means |v| and |v_ref| of the last cycle below
        ``limits.mode_switch_v_max`` (or stopped). The switch is bumpless:
        steering and arm torques follow the same law in both modes; the
        τ_wgc observer restarts from zero.

        Raises:
            ConfigError: ``mode`` is not a platform mode.
            InfeasibleError: The platform moves too fast to switch.
        """
        try:
            mode = PlatformMode(mode)
        except ValueError as exc:
            raise ConfigError(f'platform_mode: {mode!r} is not torque or velocity') from exc
        if mode is self._ctx.platform_mode and self._pending_mode is None:
            return
        ok, why = self._switch_is_safe()
        if not ok:
            raise InfeasibleError(why)
        self._pending_mode = mode

    def set_config(self, config: ControllerConfig) -> None:
        """Use ``config`` from the next cycle on (all parameters at once).

        Raises:
            ConfigError: Not a ControllerConfig, or a read-only parameter
                changes while a trajectory is active (hold or stop first).
            InfeasibleError: It changes the platform mode while that is unsafe.
        """
        if not isinstance(config, ControllerConfig):
            raise ConfigError(f'config: expected a ControllerConfig, got {type(config).__name__}')
        current = self._pending_config or self._ctx.config
        ro = current.read_only_changes(config)
        if ro and self._initialized and self._phase in (Phase.TRACKING, Phase.REGULATION):
            raise ConfigError(
                f'read-only parameters {ro} cannot change while a trajectory is active'
            )
        if config.platform_mode is not self._ctx.platform_mode:
            ok, why = self._switch_is_safe()
            if not ok:
                raise InfeasibleError(why)
        self._pending_config = config

    # ------------------------------------------------------------------ cycle

    @staticmethod
    def _check_state(state) -> None:
        if not isinstance(state, RobotState):
            raise ShapeError('state', ('RobotState',), (type(state).__name__,))

    def _apply_pending(self, state: RobotState) -> None:
        ctx = self._ctx
        cfg = self._pending_config
        if cfg is not None:
            self._pending_config = None
            mode_changed = cfg.control_mode is not ctx.config.control_mode
            old_mode = ctx.platform_mode
            ctx.apply_config(cfg)
            ctx.platform_mode = cfg.platform_mode
            if cfg.platform_mode is not old_mode:
                ctx.wgc.reset()
            ctx.invalidate_damping()
            if mode_changed and self._initialized:
                ctx.model.update(state.q, state.q_dot)
                self._trajectory = None
                self._paused = None
                self._hold_ref = self._at_rest_reference(state.stamp)
                if self._phase is not Phase.STOPPED:
                    self._phase = Phase.HOLD
        if self._pending_mode is not None:
            ctx.platform_mode = self._pending_mode
            self._pending_mode = None
            ctx.wgc.reset()

    def step(self, state: RobotState) -> tuple[WholeBodyCommand, ControllerDiagnostics]:
        """Run one control cycle on the measured ``state``.

        The first call without a :meth:`reset` resets on that state.

        Returns:
            (command, diagnostics). The command is always finite and within
            every limit; on an internal failure it is the safe stop.

        Raises:
            ShapeError: If ``state`` is not a RobotState.
        """
        self._check_state(state)
        self._apply_pending(state)
        if not self._initialized:
            self._reset(state, keep_trajectory=True)
        ctx = self._ctx
        ctx.advance_time(state.stamp)
        try:
            cmd, diag = self._run_law(state)
            if not _command_is_finite(cmd):
                raise InfeasibleError('non-finite command computed')
        except (RoverWbcError, ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
            self.stop(f'internal failure: {type(exc).__name__}: {exc}')
            cmd, diag = self._safe_stop(state)
        self._last_diag = diag
        return cmd, diag

    def _run_law(self, state: RobotState):
        phase = self._phase
        task = self._ctx.config.control_mode is ControlMode.TASK
        if phase is Phase.STOPPED:
            return self._stop_law.step(state, None, Phase.STOPPED)
        if phase is Phase.HOLD:
            ref = self._hold_ref
            self._last_ref = ref
            law = self._hold_law if task else self._joint
            return law.step(state, ref, Phase.HOLD)
        traj = self._trajectory
        ref = traj.sample(state.stamp - self._time_offset)
        if ref.stopped and phase is Phase.TRACKING:
            self._ctx.invalidate_damping()
            if getattr(traj, 'hold_final', True):
                phase = Phase.REGULATION
            else:
                phase = Phase.HOLD
                self._hold_ref = ref
                self._trajectory = None
            self._phase = phase
        self._last_ref = ref
        if phase is Phase.TRACKING:
            law = self._task if task else self._joint
        elif phase is Phase.REGULATION:
            law = self._regulation if task else self._joint
        else:
            law = self._hold_law if task else self._joint
        return law.step(state, ref, phase)

    def _safe_stop(self, state: RobotState):
        try:
            cmd, diag = self._stop_law.step(state, None, Phase.STOPPED)
            if _command_is_finite(cmd):
                return cmd, diag
        except (RoverWbcError, ArithmeticError, ValueError, np.linalg.LinAlgError):
            pass
        return safe_stop_command(state, self._ctx), stop_diagnostics(
            state, self._ctx, np.eye(4), self._fault
        )


__all__ = ['WholeBodyController']
