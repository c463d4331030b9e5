"""rclpy base node of the bridges: state out, commands in, command watchdog.

:class:`BridgeNode` is what the simulator bridge (``sim_bridge.node``) and
the hardware bridge share. Given a :class:`~rover_wbc.bridge.robot_backend.RobotBackend`
it

* publishes ``joint_states`` (sensor_msgs/JointState, all 14 joints of
  ``ALL_JOINTS``) and ``odom`` (nav_msgs/Odometry from wheel odometry,
  ``odom`` → ``base_link``, twist in ``base_link``) from a
  :class:`~rover_wbc.bridge.backend_state.BackendState` when the subclass
  calls :meth:`BridgeNode.publish_state`;
* subscribes ``steering_command``, ``wheel_command`` and
  ``arm_torque_command`` (rover_wbc_msgs), checks every message (joint names,
  sizes, finiteness, mode; :mod:`rover_wbc.bridge.setpoints`), drops bad ones
  with a throttled warning, and keeps the newest valid one of each;
* runs a :class:`~rover_wbc.bridge.command_watchdog.CommandWatchdog` over the
  three channels: :meth:`BridgeNode.apply_commands` writes the combined
  command to the backend while every channel is fresh and applies the
  backend's safe stop otherwise (warned once per trip);
* offers ``~/resume`` (std_srvs/Trigger) to leave a watchdog trip when
  ``watchdog.auto_resume`` is false.

Parameters declared here: ``watchdog.timeout`` (s) and ``watchdog.auto_resume``
(bool); both may be changed at run time.

What a subclass provides: the loop (a timer, a bus thread, lockstep), the
time base (override :meth:`BridgeNode.command_time` and
:meth:`BridgeNode.state_stamp_ns` if the backend has its own clock, as the
simulator does), and any extra topics. Command ages are measured on
:meth:`command_time` at receipt, not from header stamps. Hook
:meth:`BridgeNode.on_command` is called after each valid command.

All topic and service names are relative, so a namespace or remapping works.
"""

from __future__ import annotations

from nav_msgs.msg import Odometry
from rcl_interfaces.msg import (
    FloatingPointRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from rover_wbc.bridge.backend_state import BackendState
from rover_wbc.bridge.command_watchdog import CommandWatchdog, WatchdogStatus
from rover_wbc.bridge.robot_backend import RobotBackend
from rover_wbc.bridge.setpoints import (
    arm_from_msg,
    combine,
    drive_from_msg,
    steering_from_msg,
)
from rover_wbc.bridge.state_messages import fill_joint_state, fill_odometry, init_joint_state
from rover_wbc.exceptions import ConfigError, RoverWbcError
from rover_wbc_msgs.msg import ArmTorqueCommand, SteeringCommand, WheelCommand

STATE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
"""QoS of every bridge topic (reliable, depth 10, as wbc_node uses)."""


def float_descriptor(description: str, lo: float, hi: float, read_only: bool = False):
    """Return a ParameterDescriptor for a double in [lo, hi]."""
    return ParameterDescriptor(
        type=ParameterType.PARAMETER_DOUBLE,
        description=description,
        read_only=read_only,
        floating_point_range=[FloatingPointRange(from_value=lo, to_value=hi, step=0.0)],
    )


class BridgeNode(Node):
    """Base class of the bridge nodes (see the module docstring).

    Args:
        node_name: ROS node name.
        backend: The robot backend the node serves, or a factory called as
            ``backend(node)`` right after the node exists (so the backend can
            be built from parameters the factory declares on the node).
        watchdog_timeout: Default of ``watchdog.timeout``, s.
        auto_resume: Default of ``watchdog.auto_resume``.
        **kwargs: Passed to ``rclpy.node.Node`` (namespace, parameter_overrides, ...).

    Raises:
        ConfigError: If ``backend`` is not a RobotBackend or a parameter is invalid.
    """

    def __init__(
        self,
        node_name: str,
        backend,
        *,
        watchdog_timeout: float = 0.1,
        auto_resume: bool = False,
        **kwargs,
    ) -> None:
        """Create publishers, subscriptions, the watchdog and the resume service."""
        super().__init__(node_name, **kwargs)
        if not isinstance(backend, RobotBackend) and callable(backend):
            backend = backend(self)
        if not isinstance(backend, RobotBackend):
            raise ConfigError(f'backend: expected a RobotBackend, got {type(backend).__name__}')
        self._backend = backend
        timeout = self.declare_parameter(
            'watchdog.timeout',
            float(watchdog_timeout),
            float_descriptor(
                'Commands older than this (s, receipt time) trigger the safe stop', 1e-3, 60.0
            ),
        ).value
        auto = self.declare_parameter(
            'watchdog.auto_resume',
            bool(auto_resume),
            ParameterDescriptor(
                type=ParameterType.PARAMETER_BOOL,
                description='Leave a watchdog trip by itself once commands are fresh again '
                '(false: only the ~/resume service does)',
            ),
        ).value
        self._watchdog = CommandWatchdog(timeout, auto_resume=auto)
        self.add_on_set_parameters_callback(self._on_set_watchdog_parameters)

        self._pub_joint_states = self.create_publisher(JointState, 'joint_states', STATE_QOS)
        self._pub_odom = self.create_publisher(Odometry, 'odom', STATE_QOS)
        self._joint_msg = JointState()
        init_joint_state(self._joint_msg)
        self._odom_msg = Odometry()
        self.create_subscription(
            SteeringCommand, 'steering_command', self._on_steering, STATE_QOS
        )
        self.create_subscription(WheelCommand, 'wheel_command', self._on_wheel, STATE_QOS)
        self.create_subscription(
            ArmTorqueCommand, 'arm_torque_command', self._on_arm, STATE_QOS
        )
        self.create_service(Trigger, '~/resume', self._on_resume)

        self._setpoints = {'steering': None, 'wheel': None, 'arm': None}
        self._command = None
        self._command_dirty = False
        self._stopped = False
        self.rejected_commands = 0
        """Number of command messages dropped as malformed."""
        self.applied_commands = 0
        """Number of cycles in which the commanded values were applied."""
        self.safe_stop_cycles = 0
        """Number of cycles in which the safe stop was applied."""

    # --- accessors ----------------------------------------------------------------

    @property
    def backend(self) -> RobotBackend:
        """The robot backend."""
        return self._backend

    @property
    def watchdog(self) -> CommandWatchdog:
        """The command watchdog."""
        return self._watchdog

    @property
    def setpoints(self) -> dict:
        """Newest valid setpoint per channel ('steering', 'wheel', 'arm'), None if none yet."""
        return dict(self._setpoints)

    # --- time base (override in subclasses with their own clock) -----------------

    def command_time(self) -> float:
        """Time on which command ages are measured, s (default: the node clock)."""
        return self.get_clock().now().nanoseconds * 1e-9

    def state_stamp_ns(self, state: BackendState) -> int:
        """Header stamp of the state messages, ns (default: the node clock now)."""
        return self.get_clock().now().nanoseconds

    # --- commands -------------------------------------------------------------------

    def _receive(self, channel: str, parser, msg) -> None:
        try:
            setpoint = parser(msg)
        except RoverWbcError as exc:
            self.rejected_commands += 1
            self.get_logger().warn(
                f'dropped malformed {channel} command ({self.rejected_commands} so far): {exc}',
                throttle_duration_sec=1.0,
            )
            return
        self._setpoints[channel] = setpoint
        self._command_dirty = True
        self._watchdog.feed(channel, self.command_time())
        self.on_command(channel, setpoint)

    def _on_steering(self, msg: SteeringCommand) -> None:
        self._receive('steering', steering_from_msg, msg)

    def _on_wheel(self, msg: WheelCommand) -> None:
        self._receive('wheel', drive_from_msg, msg)

    def _on_arm(self, msg: ArmTorqueCommand) -> None:
        self._receive('arm', arm_from_msg, msg)

    def on_command(self, channel: str, setpoint) -> None:
        """Handle a valid command (hook; channel name and parsed setpoint); default: nothing."""

    def clear_commands(self) -> None:
        """Forget every received command; the watchdog waits for fresh ones (no trip)."""
        self._setpoints = dict.fromkeys(self._setpoints)
        self._command = None
        self._command_dirty = False
        self._watchdog.reset()

    def latest_command(self):
        """Return the newest complete WholeBodyCommand, or None while a channel is missing."""
        if self._command_dirty:
            s = self._setpoints
            if s['steering'] is not None and s['wheel'] is not None and s['arm'] is not None:
                self._command = combine(s['steering'], s['wheel'], s['arm'])
            self._command_dirty = False
        return self._command

    def engage_safe_stop(self) -> None:
        """Apply the backend's safe stop now (once per stop; further calls are free)."""
        if not self._stopped:
            self._backend.safe_stop()
            self._stopped = True
        self.safe_stop_cycles += 1

    def apply_commands(self, now: float | None = None) -> bool:
        """Write the newest command to the backend if the watchdog allows, else safe-stop.

        Args:
            now: Time for the watchdog, s (default :meth:`command_time`).

        Returns:
            True if the commanded values were applied this cycle.
        """
        now = self.command_time() if now is None else now
        dirty = self._command_dirty
        check = self._watchdog.check(now)
        if check.tripped_now:
            self.get_logger().warn(
                f'command watchdog tripped: {", ".join(check.stale)} older than '
                f'{self._watchdog.timeout} s; safe stop (drives zero, steering holding, '
                f'arm safe hold)'
                + ('' if self._watchdog.auto_resume else '; call ~/resume to continue')
            )
        if check.resumed_now:
            self.get_logger().info('commands fresh again: leaving the safe stop')
        if not check.ok:
            self.engage_safe_stop()
            return False
        command = self.latest_command()
        if command is None:  # cannot happen while ACTIVE; defensive
            self.engage_safe_stop()
            return False
        if dirty or self._stopped:
            self._backend.write(command)
            self._stopped = False
        self.applied_commands += 1
        return True

    def trip_watchdog(self, reason: str) -> None:
        """Force the safe stop now (e.g. a lockstep timeout); warns once per trip."""
        if self._watchdog.trip():
            self.get_logger().warn(
                f'command watchdog tripped: {reason}; safe stop (drives zero, steering '
                f'holding, arm safe hold)'
            )
        self.engage_safe_stop()

    def _on_resume(self, request, response):
        if self._watchdog.status is not WatchdogStatus.TRIPPED:
            response.success = True
            response.message = f'watchdog is {self._watchdog.status.value}; nothing to resume'
            return response
        ok = self._watchdog.resume(self.command_time())
        response.success = ok
        if ok:
            response.message = 'resumed: commands are applied again'
            self.get_logger().info('watchdog resumed by ~/resume')
        else:
            stale = ', '.join(self._watchdog.stale_channels(self.command_time()))
            response.message = f'cannot resume: stale commands on {stale}'
        return response

    def _on_set_watchdog_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name == 'watchdog.timeout':
                if not p.value > 0.0:
                    return SetParametersResult(
                        successful=False, reason=f'watchdog.timeout must be > 0, got {p.value}'
                    )
                self._watchdog.timeout = p.value
            elif p.name == 'watchdog.auto_resume':
                self._watchdog.auto_resume = bool(p.value)
        return SetParametersResult(successful=True)

    # --- state ------------------------------------------------------------------------

    def publish_state(self, state: BackendState, t_ns: int | None = None) -> None:
        """Publish ``joint_states`` and ``odom`` from ``state``, stamped ``t_ns`` (ns).

        Args:
            state: The backend's sample.
            t_ns: Header stamp, ns (default :meth:`state_stamp_ns`).
        """
        t_ns = self.state_stamp_ns(state) if t_ns is None else int(t_ns)
        fill_joint_state(self._joint_msg, state.joints, t_ns)
        fill_odometry(self._odom_msg, state.odom, t_ns)
        self._pub_joint_states.publish(self._joint_msg)
        self._pub_odom.publish(self._odom_msg)
