"""wbc_node's ROS parameters: declaration with descriptors, validation, cycle-boundary updates.

Two families of parameters, declared the same way:

- the controller's, exactly :data:`rover_wbc.controller_config.PARAMETERS`
  (gains Ω, K, ζ, L, G, limits, modes);
- the node's own, :data:`NODE_PARAMETERS` (loop rate and trigger, input
  timeouts, topic names, frames, diagnostics rate, safety damping, goal
  limits, recording).

Each gets a ``ParameterDescriptor``: the type from its default, the unit and
range in the description, a ``FloatingPointRange`` / ``IntegerRange`` for
scalars (rclpy enforces those itself), the element range and the length for
arrays and the choices for strings in ``additional_constraints``, and
``read_only`` where a change at run time is unsafe (rclpy refuses those).

A ``ros2 param set`` (the standard ``~/set_parameters`` service) is checked in
the on-set callback: the controller's parameters as a whole through
:meth:`ControllerConfig.from_parameters` (so a value that is in range but
inconsistent with another is refused as well), the node's through their
spec; a refusal returns ``SetParametersResult(successful=False, reason=...)``
and the old values stay. Accepted changes are collected in a
:class:`PendingUpdate` that the control loop takes at the start of its next
cycle (:meth:`NodeParameters.take_pending`), so everything set by one service
call takes effect at the same cycle boundary.
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.parameter import Parameter

from rover_wbc.controller_config import PARAMETERS, ControllerConfig, ParameterSpec
from rover_wbc.exceptions import ConfigError
from rover_wbc.names import BASE_FRAME, ODOM_FRAME

LOOP_TRIGGERS = ('timer', 'state')
TIMER_CLOCKS = ('steady', 'ros')
COMPRESSIONS = ('none', 'lz4', 'zstd')

TOPIC_DEFAULTS = (
    ('joint_states', 'sensor_msgs/JointState in'),
    ('odom', 'nav_msgs/Odometry (wheel odometry) in'),
    ('task_trajectory', 'rover_wbc_msgs/TaskTrajectory goals in'),
    ('joint_trajectory', 'trajectory_msgs/JointTrajectory goals in'),
    ('goal_pose', 'geometry_msgs/PoseStamped goals in'),
    ('steering_command', 'rover_wbc_msgs/SteeringCommand out'),
    ('wheel_command', 'rover_wbc_msgs/WheelCommand out'),
    ('arm_torque_command', 'rover_wbc_msgs/ArmTorqueCommand out'),
    ('controller_state', 'rover_wbc_msgs/ControllerState out'),
    ('goal_status', 'rover_wbc_msgs/GoalStatus out'),
)

NODE_PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec('loop.rate', 1000.0, 'Hz', 'Control loop rate (timer trigger; nominal period '
                  'for timing statistics)', 1.0, 10000.0, read_only=True),
    ParameterSpec('loop.trigger', 'timer', '',
                  'timer: cycles paced by a timer (rover, real-time sim); state: one cycle per '
                  'joint_states with a matching odom (lockstep sim)', read_only=True,
                  choices=LOOP_TRIGGERS),
    ParameterSpec('loop.timer_clock', 'ros', '',
                  'Clock of the loop timer: ros (node clock: system time, or /clock under '
                  'use_sim_time) or steady (monotonic)', read_only=True, choices=TIMER_CLOCKS),
    ParameterSpec('loop.timing_window', 2000, 'cycles',
                  'Cycles covered by the timing percentiles', 10, 1000000, read_only=True),
    ParameterSpec('input.joint_states_timeout', 0.05, 's',
                  'joint_states older than this (stamp age, or time since the last valid one) '
                  'mean a safe stop', 1e-3, 60.0),
    ParameterSpec('input.odom_timeout', 0.05, 's',
                  'odom older than this (stamp age, or time since the last valid one) mean a '
                  'safe stop', 1e-3, 60.0),
    ParameterSpec('input.check_stamp_age', True, '',
                  'true: also refuse messages whose header.stamp is older than the timeout on '
                  'the node clock; false: only the receipt gap is checked (clocks not '
                  'synchronised)'),
    ParameterSpec('frames.odom', ODOM_FRAME, '', 'Expected odom header.frame_id; frame of goals',
                  read_only=True),
    ParameterSpec('frames.base', BASE_FRAME, '', 'Expected odom child_frame_id', read_only=True),
    ParameterSpec('controller_state.decimation', 1, 'cycles',
                  'Publish controller_state every N cycles', 1, 100000),
    ParameterSpec('diagnostics.rate', 1.0, 'Hz', 'Rate of /diagnostics', 0.01, 100.0,
                  read_only=True),
    ParameterSpec('safety.arm_damping', 2.0, 'Nms/rad',
                  "Joint damping of the arm in the node's own safe stop (tau = -D eta_dot)",
                  0.0, 100.0),
    ParameterSpec('safety.check_rate', 50.0, 'Hz',
                  'Rate of the input watchdog when the loop waits for state messages', 1.0,
                  1000.0, read_only=True),
    ParameterSpec('goal.ee_speed_max', 0.3, 'm/s',
                  'Task goals whose end-effector speed exceeds this are refused', 1e-3, 10.0),
    ParameterSpec('goal.ee_angular_speed_max', 1.0, 'rad/s',
                  'Task goals whose end-effector angular speed exceeds this are refused',
                  1e-3, 20.0),
    ParameterSpec('goal.platform_yaw_rate_max', 0.5, 'rad/s',
                  'Joint goals whose platform yaw rate exceeds this are refused', 1e-3, 10.0),
    ParameterSpec('goal.pose_speed', 0.1, 'm/s',
                  'Peak end-effector speed of the minimum-jerk motion to a goal_pose',
                  1e-3, 10.0),
    ParameterSpec('goal.pose_angular_speed', 0.3, 'rad/s',
                  'Peak angular speed of the minimum-jerk motion to a goal_pose', 1e-3, 20.0),
    ParameterSpec('goal.pose_min_duration', 1.0, 's',
                  'Shortest minimum-jerk motion to a goal_pose', 1e-2, 3600.0),
    ParameterSpec('recording.path', '', '',
                  'MCAP file to record inputs, commands and state to (empty: no recording)',
                  read_only=True),
    ParameterSpec('recording.compression', 'none', '', 'MCAP chunk compression',
                  read_only=True, choices=COMPRESSIONS),
) + tuple(
    ParameterSpec(f'topics.{name}', name, '', f'Topic name: {what}', read_only=True)
    for name, what in TOPIC_DEFAULTS
)
"""The node's own parameters (besides the controller's)."""

CONTROLLER_NAMES = frozenset(p.name for p in PARAMETERS)
ALL_SPECS: dict[str, ParameterSpec] = {p.name: p for p in PARAMETERS + NODE_PARAMETERS}

_TYPES = {
    'float': ParameterType.PARAMETER_DOUBLE,
    'int': ParameterType.PARAMETER_INTEGER,
    'str': ParameterType.PARAMETER_STRING,
    'bool': ParameterType.PARAMETER_BOOL,
    'float_array': ParameterType.PARAMETER_DOUBLE_ARRAY,
    'int_array': ParameterType.PARAMETER_INTEGER_ARRAY,
}


def descriptor_for(spec: ParameterSpec) -> ParameterDescriptor:
    """Return the ROS ParameterDescriptor of ``spec`` (type, unit, range, read-only)."""
    kind = spec.kind
    unit = f' [{spec.unit}]' if spec.unit else ''
    constraints = []
    d = ParameterDescriptor(
        name=spec.name,
        type=_TYPES[kind],
        description=f'{spec.description}{unit}',
        read_only=spec.read_only,
    )
    lo = -float('inf') if spec.min is None else spec.min
    hi = float('inf') if spec.max is None else spec.max
    if kind == 'float' and (spec.min is not None or spec.max is not None):
        d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi),
                                                     step=0.0)]
    elif kind == 'int' and spec.min is not None and spec.max is not None:
        d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    if kind.endswith('_array'):
        constraints.append(f'exactly {spec.length} elements')
        if spec.min is not None or spec.max is not None:
            constraints.append(f'each in [{lo}, {hi}]{unit}')
    if spec.choices:
        constraints.append('one of ' + ', '.join(spec.choices))
    if spec.read_only:
        constraints.append('read-only: set at start-up (parameter file or --ros-args -p)')
    d.additional_constraints = '; '.join(constraints)
    return d


def _coerce_override(spec: ParameterSpec, param: Parameter) -> Parameter:
    """Turn integer overrides of double parameters into doubles (YAML `1` for `1.0`)."""
    kind = spec.kind
    if kind == 'float' and param.type_ == Parameter.Type.INTEGER:
        return Parameter(param.name, Parameter.Type.DOUBLE, float(param.value))
    if kind == 'float_array' and param.type_ == Parameter.Type.INTEGER_ARRAY:
        return Parameter(param.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in param.value])
    return param


def _plain(value):
    """Return a parameter value as a plain Python value (lists for arrays)."""
    if isinstance(value, str | bool | int | float):
        return value
    return list(value)


@dataclasses.dataclass(frozen=True)
class PendingUpdate:
    """Parameter changes accepted since the last cycle boundary.

    Attributes:
        config: The new controller configuration, or None if no controller
            parameter changed.
        node_values: Changed node parameters, name -> value.
    """

    config: ControllerConfig | None
    node_values: dict


class NodeParameters:
    """Declare, validate and hand over the parameters of ``node``.

    Args:
        node: The rclpy node (parameters not declared yet).
        platform_mode_guard: Called with the requested platform mode value
            ('torque' | 'velocity') when a parameter set changes it; returns
            a refusal reason, or '' when the switch is safe now.

    Raises:
        ConfigError: If the start-up values (parameter file, -p overrides)
            are not a valid controller configuration or node setting.
    """

    def __init__(self, node, platform_mode_guard: Callable[[str], str] | None = None) -> None:
        self._node = node
        self._guard = platform_mode_guard
        overrides = getattr(node, '_parameter_overrides', None)
        for spec in PARAMETERS + NODE_PARAMETERS:
            if isinstance(overrides, dict) and spec.name in overrides:
                overrides[spec.name] = _coerce_override(spec, overrides[spec.name])
            try:
                node.declare_parameter(spec.name, _plain(spec.default), descriptor_for(spec))
            except Exception as exc:  # rclpy raises several unrelated exception types here
                raise ConfigError(f'parameter {spec.name}: {exc}') from exc
        self._controller_values = {
            p.name: _plain(node.get_parameter(p.name).value) for p in PARAMETERS
        }
        self.values = {
            p.name: self._check_node_value(p.name, node.get_parameter(p.name).value)
            for p in NODE_PARAMETERS
        }
        self.config = ControllerConfig.from_parameters(self._controller_values)
        self._pending_config: ControllerConfig | None = None
        self._pending_node: dict = {}
        self._candidate: tuple | None = None
        self._internal = False
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._on_post_set)

    @staticmethod
    def _check_node_value(name: str, value):
        spec = ALL_SPECS[name]
        if spec.kind == 'bool':
            if not isinstance(value, bool):
                raise ConfigError(f'{name}: expected true or false, got {value!r}')
            return value
        return spec.coerce(_plain(value))

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        controller_changes = {}
        node_changes = {}
        for p in params:
            if p.name in CONTROLLER_NAMES:
                controller_changes[p.name] = _plain(p.value)
            elif p.name in ALL_SPECS:
                try:
                    node_changes[p.name] = self._check_node_value(p.name, p.value)
                except ConfigError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
        config = None
        if controller_changes:
            candidate = dict(self._controller_values)
            candidate.update(controller_changes)
            try:
                config = ControllerConfig.from_parameters(candidate)
            except ConfigError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            current = self._pending_config or self.config
            if (
                not self._internal
                and config.platform_mode is not current.platform_mode
                and self._guard is not None
            ):
                reason = self._guard(config.platform_mode.value)
                if reason:
                    return SetParametersResult(
                        successful=False, reason=f'platform_mode: switch refused: {reason}'
                    )
        self._candidate = (controller_changes, config, node_changes)
        return SetParametersResult(successful=True)

    def _on_post_set(self, params: list[Parameter]) -> None:
        if self._candidate is None:
            return
        controller_changes, config, node_changes = self._candidate
        self._candidate = None
        self._controller_values.update(controller_changes)
        if config is not None:
            self._pending_config = config
        self._pending_node.update(node_changes)

    def take_pending(self) -> PendingUpdate | None:
        """Return the changes accepted since the last call (None if none), and forget them.

        The control loop calls this at the start of a cycle; afterwards
        :attr:`config` and :attr:`values` hold the new values.
        """
        if self._pending_config is None and not self._pending_node:
            return None
        update = PendingUpdate(self._pending_config, dict(self._pending_node))
        if self._pending_config is not None:
            self.config = self._pending_config
        self.values.update(self._pending_node)
        self._pending_config = None
        self._pending_node = {}
        return update

    def set_internally(self, name: str, value) -> bool:
        """Set parameter ``name`` from inside the node (e.g. after a platform-mode service call).

        The platform-mode guard is skipped (the caller has switched already);
        every other check applies. Returns whether the value was accepted.
        """
        self._internal = True
        try:
            result = self._node.set_parameters([Parameter(name, value=value)])[0]
        finally:
            self._internal = False
        return result.successful
