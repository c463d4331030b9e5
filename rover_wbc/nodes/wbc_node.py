"""wbc_node: the whole-body control node (1 kHz loop, goals over topics, ros2 param tuning).

Run it as ``ros2 run rover_wbc wbc_node --ros-args --params-file config/sim.yaml``
(or ``python -m rover_wbc.nodes.wbc_node --ros-args ...``). docs/wbc_node.md
describes topics, services, parameters, timing and safety; in short:

- in: ``joint_states``, ``odom`` (checked: names, sizes, finiteness, frames,
  age), goals on ``task_trajectory``, ``joint_trajectory``, ``goal_pose``;
- out: ``steering_command``, ``wheel_command``, ``arm_torque_command`` (header
  stamp = the stamp of the joint state acted on), ``controller_state``,
  ``goal_status``, ``/diagnostics`` (~1 Hz);
- services: ``~/hold``, ``~/set_platform_mode``, ``~/emergency_stop``,
  ``~/reset_emergency_stop``; parameters through the standard services.

Threading: one thread, rclpy's EventsExecutor (measured here: 1 kHz with
p99 period 1.17 ms against 1.43 ms for the SingleThreadedExecutor). All
callbacks (inputs, timer, services, parameter sets) run in that thread, so a
cycle never sees a half-applied update; parameter changes and goals are
handed to the controller at the start of the next cycle or between cycles.
"""

from __future__ import annotations

import dataclasses
import math
import signal
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory as JointTrajectoryMsg

from rover_wbc.controller_diagnostics import ControllerDiagnostics
from rover_wbc.description import RobotDescription, jaco2
from rover_wbc.exceptions import ConfigError, InfeasibleError, NonFiniteError, RoverWbcError
from rover_wbc.nodes.diagnostics import NodeSnapshot, diagnostic_array
from rover_wbc.nodes.goal_conversion import (
    GoalContext,
    GoalLimits,
    blend_from_reference,
    goal_pose_trajectory,
    joint_trajectory_from_msg,
    platform_transform,
    task_trajectory_from_msg,
)
from rover_wbc.nodes.loop_timing import LoopTiming
from rover_wbc.nodes.message_conversion import (
    CommandMessages,
    JointStateParser,
    OdometryParser,
    check_age,
    diagnostics_finite,
    fill_controller_state,
    robot_state_from,
)
from rover_wbc.nodes.parameters import NodeParameters
from rover_wbc.nodes.recorder import McapRecorder
from rover_wbc.nodes.safety import (
    Fault,
    InputWatchdog,
    SafetyMonitor,
    enforce_torque_limits,
    safe_stop_command,
)
from rover_wbc.robot_state import ControlMode, Phase, PlatformMode, RobotState
from rover_wbc.trajectories import JointReference, TaskReference
from rover_wbc.whole_body_controller import WholeBodyController
from rover_wbc.whole_body_model import WholeBodyModel
from rover_wbc_msgs.msg import (
    ArmTorqueCommand,
    ControllerState,
    GoalStatus,
    SteeringCommand,
    WheelCommand,
)
from rover_wbc_msgs.msg import TaskTrajectory as TaskTrajectoryMsg
from rover_wbc_msgs.srv import SetPlatformMode

INPUTS = ('joint_states', 'odom')
REFUSAL_LOG_PERIOD = 1.0
"""Refused input messages are logged at most once per this many s per input and error kind."""
SUMMARY_EVERY = 5
"""The timing percentiles are recomputed every this many watchdog ticks."""
INPUT_FAULTS = {'joint_states': Fault.STALE_JOINT_STATES, 'odom': Fault.STALE_ODOM}


def _stamp_ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


class WbcNode(Node):
    """The whole-body control node.

    Args:
        node_name: ROS node name (default ``wbc_node``, the key in parameter files).
        description: Robot description (default: ``RobotDescription.default()``).
        **kwargs: Passed to :class:`rclpy.node.Node` (e.g. parameter_overrides).

    Raises:
        ConfigError: If the parameters do not form a valid configuration.
    """

    def __init__(
        self,
        node_name: str = 'wbc_node',
        description: RobotDescription | None = None,
        **kwargs,
    ) -> None:
        super().__init__(node_name, **kwargs)
        self._params = NodeParameters(self, platform_mode_guard=self._platform_mode_refusal)
        v = self._params.values
        self._trigger = v['loop.trigger']
        self._period = 1.0 / v['loop.rate']
        self._description = description or RobotDescription.default()
        geometry = self._description.geometry
        self._model = WholeBodyModel(self._description)
        self._controller = WholeBodyController(self._model, self._params.config)
        self._drive_torque_cap = float(geometry.drive_torque_limit)

        self._joint_parser = JointStateParser()
        self._odom_parser = OdometryParser(v['frames.odom'], v['frames.base'])
        self._watchdog = InputWatchdog(self._input_timeouts())
        self._safety = SafetyMonitor()
        self._timing = LoopTiming(
            self._period,
            window=v['loop.timing_window'],
            count_compute_overruns=self._trigger == 'state',
        )
        self._commands = CommandMessages(SteeringCommand, WheelCommand, ArmTorqueCommand)
        self._state_msg = ControllerState()
        self._state_msg.header.frame_id = v['frames.odom']

        self._joints = None
        self._joints_stamp = None  # builtin_interfaces/Time of the latest valid joint state
        self._odom = None
        self._odom_stamp_ns: int | None = None
        self._robot_state: RobotState | None = None
        self._robot_state_key: tuple | None = None
        self._last_cycled_ns: int | None = None
        self._started = False
        self._held = False
        self._controller_untrusted = False
        self._goal_reference = None
        self._last_diag: ControllerDiagnostics | None = None
        self._last_cycle_mono = 0.0
        self._refused = dict.fromkeys(INPUTS, 0)
        self._refusal_logged: dict = {}
        self._refused_reported = 0
        self._goals_accepted = 0
        self._goals_refused = 0
        self._last_goal = ''
        self._supervise_ticks = 0

        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        topic = {name: v[f'topics.{name}'] for name in (
            'joint_states', 'odom', 'task_trajectory', 'joint_trajectory', 'goal_pose',
            'steering_command', 'wheel_command', 'arm_torque_command', 'controller_state',
            'goal_status')}
        self._topics = topic
        self._recorder = None
        if v['recording.path']:
            self._recorder = McapRecorder(
                v['recording.path'],
                {
                    topic['joint_states']: JointState,
                    topic['odom']: Odometry,
                    topic['task_trajectory']: TaskTrajectoryMsg,
                    topic['joint_trajectory']: JointTrajectoryMsg,
                    topic['goal_pose']: PoseStamped,
                    topic['steering_command']: SteeringCommand,
                    topic['wheel_command']: WheelCommand,
                    topic['arm_torque_command']: ArmTorqueCommand,
                    topic['controller_state']: ControllerState,
                    topic['goal_status']: GoalStatus,
                    '/diagnostics': DiagnosticArray,
                },
                compression=v['recording.compression'],
            )

        self._pub_steering = self.create_publisher(SteeringCommand, topic['steering_command'],
                                                   reliable)
        self._pub_wheel = self.create_publisher(WheelCommand, topic['wheel_command'], reliable)
        self._pub_arm = self.create_publisher(ArmTorqueCommand, topic['arm_torque_command'],
                                              reliable)
        self._pub_state = self.create_publisher(ControllerState, topic['controller_state'],
                                                reliable)
        self._pub_goal_status = self.create_publisher(GoalStatus, topic['goal_status'], reliable)
        self._pub_diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', reliable)

        self.create_subscription(JointState, topic['joint_states'], self._on_joint_states,
                                 reliable)
        self.create_subscription(Odometry, topic['odom'], self._on_odom, reliable)
        self.create_subscription(TaskTrajectoryMsg, topic['task_trajectory'],
                                 self._on_task_trajectory, reliable)
        self.create_subscription(JointTrajectoryMsg, topic['joint_trajectory'],
                                 self._on_joint_trajectory, reliable)
        self.create_subscription(PoseStamped, topic['goal_pose'], self._on_goal_pose, reliable)

        self.create_service(SetBool, '~/hold', self._srv_hold)
        self.create_service(SetPlatformMode, '~/set_platform_mode', self._srv_set_platform_mode)
        self.create_service(Trigger, '~/emergency_stop', self._srv_emergency_stop)
        self.create_service(Trigger, '~/reset_emergency_stop', self._srv_reset_emergency_stop)

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self._trigger == 'timer':
            clock = steady if v['loop.timer_clock'] == 'steady' else self.get_clock()
            self._loop_timer = self.create_timer(self._period, self._on_timer, clock=clock)
        self.create_timer(1.0 / v['safety.check_rate'], self._supervise, clock=steady)
        self.create_timer(1.0 / v['diagnostics.rate'], self._publish_diagnostics, clock=steady)
        self.get_logger().info(
            f'wbc_node: {1.0 / self._period:g} Hz, trigger {self._trigger}, control mode '
            f'{self._params.config.control_mode.value}, platform mode '
            f'{self._params.config.platform_mode.value}; waiting for {topic["joint_states"]} '
            f'and {topic["odom"]}'
        )

    # ------------------------------------------------------------------ helpers

    def _input_timeouts(self) -> dict:
        v = self._params.values
        return {'joint_states': v['input.joint_states_timeout'], 'odom': v['input.odom_timeout']}

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _goal_limits(self) -> GoalLimits:
        v = self._params.values
        cfg = self._params.config
        return GoalLimits(
            ee_speed_max=v['goal.ee_speed_max'],
            ee_angular_speed_max=v['goal.ee_angular_speed_max'],
            platform_speed_max=cfg.limits.v_ref_max,
            platform_yaw_rate_max=v['goal.platform_yaw_rate_max'],
            joint_velocity_max=tuple(jaco2.JOINT_VELOCITY_LIMITS),
            pose_speed=v['goal.pose_speed'],
            pose_angular_speed=v['goal.pose_angular_speed'],
            pose_min_duration=v['goal.pose_min_duration'],
        )

    def _torque_limits(self) -> tuple[np.ndarray, np.ndarray]:
        lim = self._params.config.limits
        arm = np.asarray(lim.arm_torque_max, dtype=float)
        wheel = np.full(4, min(float(lim.drive_torque_max), self._drive_torque_cap))
        return arm, wheel

    def _record(self, topic: str, msg) -> None:
        if self._recorder is not None:
            self._recorder.write(topic, msg, self.get_clock().now().nanoseconds)

    def _refuse_input(self, name: str, exc: Exception) -> None:
        """Count a refused input message; log it, throttled per input and kind of error."""
        self._refused[name] += 1
        key = (name, type(exc).__name__)
        t = time.monotonic()
        if t - self._refusal_logged.get(key, -math.inf) >= REFUSAL_LOG_PERIOD:
            self._refusal_logged[key] = t
            self.get_logger().error(f'refused {name}: {exc}')

    # ------------------------------------------------------------------- inputs

    def _on_joint_states(self, msg: JointState) -> None:
        t_mono = time.monotonic()
        self._record(self._topics['joint_states'], msg)
        try:
            sample = self._joint_parser.parse(msg)
            if self._params.values['input.check_stamp_age']:
                check_age('joint_states', sample.stamp, self._now(),
                          self._params.values['input.joint_states_timeout'])
        except RoverWbcError as exc:
            self._refuse_input('joint_states', exc)
            return
        self._joints = sample
        self._joints_stamp = msg.header.stamp
        self._watchdog.feed('joint_states', t_mono)
        if self._trigger == 'state':
            self._maybe_cycle_on_state()

    def _on_odom(self, msg: Odometry) -> None:
        t_mono = time.monotonic()
        self._record(self._topics['odom'], msg)
        try:
            sample = self._odom_parser.parse(msg)
            if self._params.values['input.check_stamp_age']:
                check_age('odom', sample.stamp, self._now(),
                          self._params.values['input.odom_timeout'])
        except RoverWbcError as exc:
            self._refuse_input('odom', exc)
            return
        self._odom = sample
        self._odom_stamp_ns = _stamp_ns(msg.header.stamp)
        self._watchdog.feed('odom', t_mono)
        if self._trigger == 'state':
            self._maybe_cycle_on_state()

    def _maybe_cycle_on_state(self) -> None:
        if self._joints is None or self._odom is None:
            return
        ns = _stamp_ns(self._joints_stamp)
        if ns != self._odom_stamp_ns or ns == self._last_cycled_ns:
            return
        self._last_cycled_ns = ns
        self._cycle()

    def _on_timer(self) -> None:
        self._cycle()

    def _current_state(self) -> RobotState:
        key = (id(self._joints), id(self._odom))
        if key != self._robot_state_key:
            self._robot_state = robot_state_from(self._joints, self._odom)
            self._robot_state_key = key
        return self._robot_state

    # --------------------------------------------------------------- the cycle

    def _cycle(self) -> None:
        """Run one control cycle on the latest state and publish its outputs."""
        if self._joints is None or self._odom is None:
            return  # no command before valid state has arrived on both inputs
        t_start = time.perf_counter()
        self._timing.start_cycle(t_start)
        update = self._params.take_pending()
        if update is not None:
            self._apply_update(update)
        t_mono = time.monotonic()
        self._check_inputs(t_mono)
        state = self._current_state()
        if not self._started:
            if self._safety.stopped:
                self._timing.end_cycle(time.perf_counter())
                return
            self._controller.reset(state)
            self._started = True
            self.get_logger().info('valid state on both inputs: holding the measured pose')
        command, diag, phase = self._step(state)
        self._publish(command, diag, phase)
        self._last_cycle_mono = t_mono
        self._timing.end_cycle(time.perf_counter())

    def _step(self, state: RobotState):
        """Return (command, diagnostics or None, phase to report) for this cycle."""
        if self._safety.stopped:
            return self._stopped_step(state)
        result = self._run_controller(state)
        if result is None:
            return self._stopped_step(state)
        command, diag = result
        if diag.phase is Phase.STOPPED:
            # The controller stopped itself (internal failure); it runs its safe stop.
            self._trip(Fault.CONTROLLER_ERROR, diag.fault or self._controller.fault or
                       'controller stopped')
            return command, diag, Phase.STOPPED
        return command, diag, diag.phase

    def _run_controller(self, state: RobotState):
        """Step the controller; None (and a latched fault) if it fails or is non-finite."""
        try:
            command, diag = self._controller.step(state)
            if not diagnostics_finite(diag):
                raise NonFiniteError('controller diagnostics', ())
        except NonFiniteError as exc:
            self._controller_untrusted = True
            self._trip(Fault.NON_FINITE_OUTPUT, str(exc))
            return None
        except Exception as exc:  # anything escaping the controller means a safe stop
            self._controller_untrusted = True
            self._trip(Fault.CONTROLLER_ERROR, f'{type(exc).__name__}: {exc}')
            return None
        self._last_diag = diag
        return command, diag

    def _stopped_step(self, state: RobotState):
        """Safe stop: the controller's stop law while it can be trusted, else the node's own.

        The controller's stop (drives zero, steering holding, arm gravity
        compensation with damping) runs on the latest state, with the arm
        rates zeroed when the joint states are stale (no damping on old
        rates). After the controller raised or produced a non-finite value
        the node's own safe stop is used: the same without gravity
        compensation.
        """
        if not self._controller_untrusted:
            if self._safety.has(Fault.STALE_JOINT_STATES):
                q_dot = np.array(state.q_dot)
                q_dot[3:] = 0.0
                state = dataclasses.replace(state, q_dot=q_dot)
            result = self._run_controller(state)
            if result is not None:
                return result[0], result[1], Phase.STOPPED
        return self._node_safe_stop(), None, Phase.STOPPED

    def _node_safe_stop(self):
        arm_limits, _ = self._torque_limits()
        joints_fresh = not self._safety.has(Fault.STALE_JOINT_STATES)
        return safe_stop_command(
            self._joints.steering_angles,
            self._joints.arm_velocity if joints_fresh else None,
            self._params.values['safety.arm_damping'],
            arm_limits,
        )

    def _publish(self, command, diag, phase) -> None:
        arm_limits, wheel_limits = self._torque_limits()
        command, _ = enforce_torque_limits(command, arm_limits, wheel_limits)
        stamp = self._joints_stamp
        try:
            msgs = self._commands.fill(command, stamp)
        except NonFiniteError as exc:
            self._trip(Fault.NON_FINITE_OUTPUT, str(exc))
            diag, phase = None, Phase.STOPPED
            msgs = self._commands.fill(self._node_safe_stop(), stamp)
        self._pub_steering.publish(msgs[0])
        self._pub_wheel.publish(msgs[1])
        self._pub_arm.publish(msgs[2])
        cycles = self._timing.cycles
        publish_state = cycles % self._params.values['controller_state.decimation'] == 0
        if publish_state or phase is Phase.STOPPED:
            fill_controller_state(
                self._state_msg, diag, self._timing.last_summary, stamp, phase=phase,
                platform_mode=command.platform_mode,
            )
            self._pub_state.publish(self._state_msg)
        if self._recorder is not None:
            now = self.get_clock().now().nanoseconds
            self._recorder.write(self._topics['steering_command'], msgs[0], now)
            self._recorder.write(self._topics['wheel_command'], msgs[1], now)
            self._recorder.write(self._topics['arm_torque_command'], msgs[2], now)
            if publish_state:
                self._recorder.write(self._topics['controller_state'], self._state_msg, now)

    # ------------------------------------------------------------------- safety

    def _trip(self, fault: Fault, reason: str) -> None:
        if self._safety.trip(fault, reason, time.monotonic()):
            self.get_logger().error(f'safe stop: {fault.value}: {reason}')
            self._held = False
            try:
                self._controller.stop(f'{fault.value}: {reason}')
            except Exception as exc:
                self.get_logger().error(f'controller.stop() failed: {exc}')

    def _check_inputs(self, t_mono: float) -> None:
        for name in self._watchdog.stale(t_mono):
            age = self._watchdog.age(name, t_mono)
            self._trip(INPUT_FAULTS[name], f'no valid {name} for {age:.3f} s (timeout '
                                           f'{self._watchdog.timeout(name)} s)')

    def _supervise(self) -> None:
        """Watchdog tick (steady clock): stale inputs, timing summary, stopped outputs."""
        self._supervise_ticks += 1
        if self._supervise_ticks % SUMMARY_EVERY == 0:
            self._timing.summary()
        t_mono = time.monotonic()
        self._check_inputs(t_mono)
        if not (self._started and self._safety.stopped):
            return
        # The loop may have stopped with its inputs (state trigger, or a timer on /clock):
        # keep sending the safe stop so that a bridge that is still listening gets it.
        if t_mono - self._last_cycle_mono > 2.0 * self._period:
            command, diag, phase = self._stopped_step(self._current_state())
            self._publish(command, diag, phase)

    def _platform_mode_refusal(self, mode: str) -> str:
        """Return why a platform mode switch to ``mode`` is unsafe now ('' if it is safe)."""
        if not self._started:
            return ''
        diag = self._last_diag
        if diag is None:
            return ''
        v_max = self._params.config.limits.mode_switch_v_max
        if abs(diag.v) > v_max or abs(diag.v_ref) > v_max:
            return (f'platform moving (|v| = {abs(diag.v):.3f} m/s, |v_ref| = '
                    f'{abs(diag.v_ref):.3f} m/s, limit {v_max} m/s)')
        return ''

    def _apply_update(self, update) -> None:
        """Hand accepted parameter changes to the controller and the node (cycle boundary)."""
        if update.config is not None:
            try:
                self._controller.set_config(update.config)
            except RoverWbcError as exc:
                self.get_logger().error(
                    f'parameter update refused by the controller, values restored: {exc}')
                old = self._controller.config.to_parameters()
                new = update.config.to_parameters()
                for name, value in new.items():
                    if value != old[name]:
                        self._params.set_internally(name, old[name])
        if update.node_values:
            if any(k.startswith('input.') and k.endswith('_timeout') for k in update.node_values):
                self._watchdog.set_timeouts(self._input_timeouts())
        names = (['controller'] if update.config is not None else []) + sorted(update.node_values)
        self.get_logger().info('parameters applied at cycle boundary: ' + ', '.join(names))

    # -------------------------------------------------------------------- goals

    def _goal_status(self, source: str, frame_id: str, accepted: bool, reason: str) -> None:
        msg = GoalStatus(source=source, accepted=accepted, reason=reason)
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = frame_id
        self._pub_goal_status.publish(msg)
        self._record(self._topics['goal_status'], msg)
        if accepted:
            self._goals_accepted += 1
            self._last_goal = f'{source}: accepted'
            self.get_logger().info(f'goal on {source} accepted')
        else:
            self._goals_refused += 1
            self._last_goal = f'{source}: refused: {reason}'
            self.get_logger().warning(f'goal on {source} refused: {reason}')

    def _goal_context(self) -> GoalContext:
        """Return what a new goal starts from: the controller's current reference."""
        state = self._current_state()
        ref = self._controller.current_reference
        if ref is not None and self._controller.phase is not Phase.TRACKING:
            ref = dataclasses.replace(ref, t=state.stamp)  # at rest: its time is "now"
        self._goal_reference = ref
        cfg = self._controller.config
        joints = tuple(cfg.task.null_space_joints)
        q_des = np.array(state.q)
        # The model belongs to the controller (updated at each of its steps): no FK here;
        # the desired pose of the last cycle comes with its diagnostics.
        diag = self._last_diag
        T_des = np.array(diag.T_odom_ee_des) if diag is not None else np.eye(4)
        if isinstance(ref, JointReference):
            q_des = np.array(ref.q)
        elif isinstance(ref, TaskReference):
            T_des = np.array(ref.T_odom_ee)
            if ref.q_y is not None:
                for k, j in enumerate(joints):
                    q_des[2 + j] = ref.q_y[k]
        return GoalContext(
            now=ref.t if ref is not None else state.stamp,
            T_odom_base=platform_transform(state.q[:3]),
            T_odom_ee_des=T_des,
            q_des=q_des,
            null_space_joints=joints,
            odom_frame=self._params.values['frames.odom'],
            base_frame=self._params.values['frames.base'],
        )

    def _handle_goal(self, source: str, msg, frame_id: str, build, mode: ControlMode) -> None:
        self._record(self._topics[source], msg)
        if not self._started:
            self._goal_status(source, frame_id, False,
                              'no valid joint_states and odom received yet')
            return
        if self._safety.stopped:
            self._goal_status(source, frame_id, False,
                              f'in safe stop ({self._safety.describe()}); call '
                              '~/reset_emergency_stop first')
            return
        if self._held:
            self._goal_status(source, frame_id, False,
                              'holding (~/hold true): call ~/hold with data false first')
            return
        control_mode = self._controller.config.control_mode
        if control_mode is not mode:
            self._goal_status(
                source, frame_id, False,
                f'{source} needs control_mode {mode.value}, the controller runs '
                f'{control_mode.value} (read-only parameter control_mode)')
            return
        try:
            context = self._goal_context()
            limits = self._goal_limits()
            trajectory = build(context, limits)
            trajectory = blend_from_reference(trajectory, self._goal_reference, limits)
            self._controller.set_trajectory(trajectory)
        except RoverWbcError as exc:
            self._goal_status(source, frame_id, False, str(exc))
            return
        self._goal_status(source, frame_id, True, '')

    def _on_task_trajectory(self, msg) -> None:
        self._handle_goal(
            'task_trajectory', msg, msg.header.frame_id,
            lambda ctx, lim: task_trajectory_from_msg(msg, ctx, lim), ControlMode.TASK)

    def _on_joint_trajectory(self, msg) -> None:
        self._handle_goal(
            'joint_trajectory', msg, msg.header.frame_id,
            lambda ctx, lim: joint_trajectory_from_msg(msg, ctx, lim),
            ControlMode.JOINT)

    def _on_goal_pose(self, msg) -> None:
        self._handle_goal(
            'goal_pose', msg, msg.header.frame_id,
            lambda ctx, lim: goal_pose_trajectory(msg, ctx, lim), ControlMode.TASK)

    # ----------------------------------------------------------------- services

    def _srv_hold(self, request, response):
        if not self._started:
            response.success, response.message = False, 'no valid state yet'
            return response
        if self._safety.stopped:
            response.success = False
            response.message = f'in safe stop ({self._safety.describe()})'
            return response
        try:
            if request.data:
                self._controller.hold()
                self._held = True
                response.message = 'holding the current reference'
            elif not self._held:
                response.message = 'not holding'
            else:
                self._held = False
                try:
                    self._controller.resume()
                    response.message = 'resumed the interrupted trajectory'
                except InfeasibleError:
                    response.message = 'resumed: no trajectory was interrupted, holding'
        except RoverWbcError as exc:
            response.success, response.message = False, str(exc)
            return response
        response.success = True
        self.get_logger().info(f'~/hold {request.data}: {response.message}')
        return response

    def _srv_set_platform_mode(self, request, response):
        try:
            mode = {SetPlatformMode.Request.MODE_TORQUE: PlatformMode.TORQUE,
                    SetPlatformMode.Request.MODE_VELOCITY: PlatformMode.VELOCITY}[request.mode]
        except KeyError:
            response.success, response.message = False, f'unknown mode {request.mode}'
            return response
        if self._controller.platform_mode is mode:
            response.success, response.message = True, f'already in {mode.value} mode'
            return response
        try:
            self._controller.set_platform_mode(mode)
        except RoverWbcError as exc:
            response.success, response.message = False, f'switch refused: {exc}'
            return response
        self._params.set_internally('platform_mode', mode.value)
        response.success, response.message = True, f'platform now in {mode.value} mode'
        self.get_logger().info(response.message)
        return response

    def _srv_emergency_stop(self, request, response):
        self._trip(Fault.EMERGENCY_STOP, 'requested on ~/emergency_stop')
        response.success = True
        response.message = ('emergency stop: drives to zero, steering holding, arm damping; '
                            'call ~/reset_emergency_stop to leave it')
        return response

    def _srv_reset_emergency_stop(self, request, response):
        if not self._safety.stopped:
            response.success, response.message = True, 'not stopped'
            return response
        t_mono = time.monotonic()
        stale = self._watchdog.stale(t_mono)
        never = [n for n in INPUTS if not self._watchdog.received(n)]
        if stale or never:
            response.success = False
            response.message = f'inputs not fresh: {stale + never}; faults kept'
            return response
        try:
            self._controller.reset(self._current_state())
        except RoverWbcError as exc:
            response.success, response.message = False, f'controller reset failed: {exc}'
            return response
        cleared = self._safety.clear()
        self._controller_untrusted = False
        self._held = False
        response.success = True
        response.message = ('cleared ' + ', '.join(r.fault.value for r in cleared)
                            + '; holding the measured pose')
        self.get_logger().warning(response.message)
        return response

    # -------------------------------------------------------------- diagnostics

    def _snapshot(self) -> NodeSnapshot:
        cfg = self._params.config
        if not self._started:
            phase = 'waiting'
        elif self._safety.stopped:
            phase = Phase.STOPPED.value
        elif self._last_diag is not None:
            phase = self._last_diag.phase.value
        else:
            phase = Phase.HOLD.value
        t_mono = time.monotonic()
        refused_total = sum(self._refused.values())
        since = refused_total - self._refused_reported
        self._refused_reported = refused_total
        platform = self._controller.platform_mode.value
        recording = ''
        if self._recorder is not None:
            recording = f'{self._recorder.path} ({self._recorder.messages} messages)'
        return NodeSnapshot(
            phase=phase,
            platform_mode=platform,
            control_mode=cfg.control_mode.value,
            faults=self._safety.describe(),
            stopped=self._safety.stopped,
            started=self._started,
            held=self._held,
            trigger=self._trigger,
            timing=self._timing.summary(),
            input_ages={n: self._watchdog.age(n, t_mono) for n in INPUTS},
            refused=dict(self._refused),
            refused_since_report=since,
            goals_accepted=self._goals_accepted,
            goals_refused=self._goals_refused,
            last_goal=self._last_goal,
            recording=recording,
        )

    def _publish_diagnostics(self) -> None:
        array = diagnostic_array(self._snapshot(), self.get_clock().now().to_msg())
        self._pub_diagnostics.publish(array)
        self._record('/diagnostics', array)

    def close(self) -> None:
        """Finish the recording (if any)."""
        if self._recorder is not None:
            self._recorder.close()
            self.get_logger().info(f'recording written to {self._recorder.path}')


def main(args=None) -> int:
    """Run wbc_node until SIGINT or SIGTERM; return the exit status.

    The signals set a flag that the spin loop checks between callbacks, so
    a cycle is never cut in half and the recording is finished cleanly.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = []
    previous = {sig: signal.signal(sig, lambda signum, frame: stop.append(signum))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    node = None
    try:
        try:
            node = WbcNode()
        except ConfigError as exc:
            print(f'wbc_node: invalid configuration: {exc}', file=sys.stderr)
            return 2
        from rclpy.experimental import EventsExecutor

        executor = EventsExecutor()
        executor.add_node(node)
        # EventsExecutor.spin() of rclpy 7.1 runs no callbacks here; spin_once() in a loop
        # works (one event per call) and lets the loop see the stop flag.
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except ExternalShutdownException:
        pass
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if node is not None:
            node.close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
