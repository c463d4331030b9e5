"""Conversion between ROS messages and the core's values, with the input checks.

The node converts at its edges only: incoming sensor_msgs/JointState and
nav_msgs/Odometry become a :class:`JointSample` and an :class:`OdomSample`
(checked for names, sizes, frames and finiteness), the pair becomes one
:class:`~rover_wbc.robot_state.RobotState`; the controller's
:class:`~rover_wbc.robot_state.WholeBodyCommand` and diagnostics become the
rover_wbc_msgs command and state messages. Goal messages (task and joint
trajectories, goal poses) are converted in :mod:`rover_wbc.nodes.goal_conversion`.

Every check raises :class:`~rover_wbc.exceptions.MessageError` (or
:class:`~rover_wbc.exceptions.NonFiniteError`) with a message saying what was
wrong; nothing here logs or publishes.
"""

from __future__ import annotations

from collections.abc import Sequence
import dataclasses
import math

import numpy as np

from rover_wbc.exceptions import MessageError, NonFiniteError
from rover_wbc.names import (
    ALL_JOINTS,
    ARM_JOINTS,
    BASE_FRAME,
    DRIVE_JOINTS,
    ODOM_FRAME,
    STEER_JOINTS,
)
from rover_wbc.robot_state import PlatformMode, RobotState, WholeBodyCommand
from rover_wbc.trajectories.so3 import matrix_to_quaternion_xyzw as quaternion_from_rotation

QUATERNION_NORM_TOLERANCE = 1e-3
"""Largest accepted deviation of an orientation quaternion's norm from 1."""


def stamp_to_seconds(stamp) -> float:
    """Return a builtin_interfaces/Time as float seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def seconds_to_stamp(t: float, stamp) -> None:
    """Write float seconds ``t`` (>= 0) into the builtin_interfaces/Time ``stamp`` in place."""
    ns = int(round(t * 1e9))
    stamp.sec = ns // 1_000_000_000
    stamp.nanosec = ns % 1_000_000_000


def check_age(what: str, stamp: float, now: float, timeout: float) -> float:
    """Return the age ``now - stamp`` (s) of a message, refusing stale or future stamps.

    A stamp more than ``timeout`` in the past is stale; one more than
    ``timeout`` in the future means the clocks disagree. When ``now`` is 0 (a
    node on simulation time before the first /clock message) nothing can be
    judged and the age is reported as 0.

    Raises:
        MessageError: If the message is older than ``timeout`` or from the future.
    """
    if now == 0.0:
        return 0.0
    age = now - stamp
    if age > timeout:
        raise MessageError(f'{what}: stamp {stamp:.6f} s is {age:.4f} s old (timeout {timeout} s)')
    if age < -timeout:
        raise MessageError(
            f'{what}: stamp {stamp:.6f} s is {-age:.4f} s in the future of the node clock '
            f'{now:.6f} s (clocks not synchronised, or use_sim_time not set?)'
        )
    return age


@dataclasses.dataclass(frozen=True)
class JointSample:
    """One checked sensor_msgs/JointState, reordered to :data:`rover_wbc.names.ALL_JOINTS`.

    Attributes:
        stamp: header.stamp, s.
        position: Joint positions (14,), rad.
        velocity: Joint velocities (14,), rad/s.
        effort: Joint efforts (14,), Nm (zeros when the message carried none).
    """

    stamp: float
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray

    @property
    def steering_angles(self) -> np.ndarray:
        """Steering angles φ_i (4,), rad, wheel order fl, fr, rl, rr."""
        return self.position[0:4]

    @property
    def wheel_rates(self) -> np.ndarray:
        """Wheel rolling rates (4,), rad/s."""
        return self.velocity[4:8]

    @property
    def arm_position(self) -> np.ndarray:
        """Arm joint angles η (6,), rad."""
        return self.position[8:14]

    @property
    def arm_velocity(self) -> np.ndarray:
        """Arm joint rates η̇ (6,), rad/s."""
        return self.velocity[8:14]

    @property
    def arm_effort(self) -> np.ndarray:
        """Arm joint torques (6,), Nm."""
        return self.effort[8:14]


@dataclasses.dataclass(frozen=True)
class OdomSample:
    """One checked nav_msgs/Odometry as planar platform coordinates.

    Attributes:
        stamp: header.stamp, s.
        q_platform: (x, y, θ) of base_link in odom, (3,): m, m, rad.
        q_dot_platform: Their rates in odom axes (ẋ, ẏ, θ̇), (3,): m/s, m/s, rad/s.
    """

    stamp: float
    q_platform: np.ndarray
    q_dot_platform: np.ndarray


class JointStateParser:
    """Check a sensor_msgs/JointState and reorder it to the required joints.

    Every required joint must be present exactly once; extra joints are
    ignored. ``position`` and ``velocity`` must have one entry per name;
    ``effort`` one per name or none (then zeros). Only the required joints'
    values are checked for finiteness. The name-to-index map is cached for
    the latest name list, so a bridge that always sends the same names costs
    one list comparison per message.

    Args:
        required: The joint names to extract, in output order (default: all 14).
    """

    def __init__(self, required: Sequence[str] = ALL_JOINTS) -> None:
        self._required = tuple(required)
        if len(set(self._required)) != len(self._required):
            raise MessageError(f'required joint names are not unique: {self._required}')
        self._names: list[str] | None = None
        self._index: np.ndarray | None = None

    @property
    def required(self) -> tuple[str, ...]:
        """The joint names extracted, in output order."""
        return self._required

    def _index_for(self, names: list[str]) -> np.ndarray:
        if self._names is not None and names == self._names:
            return self._index
        position = {}
        for i, name in enumerate(names):
            if name in position:
                raise MessageError(f'joint_states: joint name {name!r} appears twice')
            position[name] = i
        missing = [n for n in self._required if n not in position]
        if missing:
            raise MessageError(
                f'joint_states: missing joint(s) {missing} ({len(missing)} of '
                f'{len(self._required)} required absent)'
            )
        index = np.array([position[n] for n in self._required], dtype=np.intp)
        self._names = list(names)
        self._index = index
        return index

    def parse(self, msg) -> JointSample:
        """Return the checked :class:`JointSample` of ``msg``.

        Raises:
            MessageError: On missing or duplicate names or mismatched array sizes.
            NonFiniteError: If a required joint's position, velocity or effort is
                NaN or infinite.
        """
        names = msg.name
        n = len(names)
        if len(msg.position) != n:
            raise MessageError(
                f'joint_states: {n} names but {len(msg.position)} positions'
            )
        if len(msg.velocity) != n:
            raise MessageError(
                f'joint_states: {n} names but {len(msg.velocity)} velocities'
            )
        n_effort = len(msg.effort)
        if n_effort not in (0, n):
            raise MessageError(
                f'joint_states: {n} names but {n_effort} efforts (0 or {n} allowed)'
            )
        index = self._index_for(names)
        position = np.asarray(msg.position, dtype=np.float64)[index]
        velocity = np.asarray(msg.velocity, dtype=np.float64)[index]
        effort = (
            np.asarray(msg.effort, dtype=np.float64)[index]
            if n_effort
            else np.zeros(len(self._required))
        )
        for field, values in (('position', position), ('velocity', velocity), ('effort', effort)):
            if not np.isfinite(values).all():
                bad_index = np.flatnonzero(~np.isfinite(values))
                bad = [self._required[i] for i in bad_index]
                raise NonFiniteError(
                    f'joint_states.{field} of {bad}', tuple((int(i),) for i in bad_index)
                )
        for a in (position, velocity, effort):
            a.flags.writeable = False
        return JointSample(stamp_to_seconds(msg.header.stamp), position, velocity, effort)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Return the yaw angle (rad, about z) of a unit quaternion (x, y, z, w)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class OdometryParser:
    """Check a nav_msgs/Odometry and convert it to planar platform coordinates.

    header.frame_id must be the odom frame, child_frame_id the base frame;
    the pose and twist must be finite, the orientation quaternion of unit
    norm. The twist is given in the child (base) frame (REP 105) and is
    rotated into odom axes here: ẋ = c·vx − s·vy, ẏ = s·vx + c·vy, θ̇ = ωz.

    Args:
        odom_frame: Expected header.frame_id.
        base_frame: Expected child_frame_id.
    """

    def __init__(self, odom_frame: str = ODOM_FRAME, base_frame: str = BASE_FRAME) -> None:
        self._odom_frame = odom_frame
        self._base_frame = base_frame

    def parse(self, msg) -> OdomSample:
        """Return the checked :class:`OdomSample` of ``msg``.

        Raises:
            MessageError: On a wrong frame or a quaternion that is not unit norm.
            NonFiniteError: On a non-finite pose or twist entry.
        """
        if msg.header.frame_id != self._odom_frame:
            raise MessageError(
                f'odom: header.frame_id is {msg.header.frame_id!r}, expected '
                f'{self._odom_frame!r}'
            )
        if msg.child_frame_id != self._base_frame:
            raise MessageError(
                f'odom: child_frame_id is {msg.child_frame_id!r}, expected {self._base_frame!r}'
            )
        p = msg.pose.pose.position
        o = msg.pose.pose.orientation
        lin = msg.twist.twist.linear
        ang = msg.twist.twist.angular
        values = (p.x, p.y, o.x, o.y, o.z, o.w, lin.x, lin.y, ang.z)
        if not all(math.isfinite(v) for v in values):
            labels = ('x', 'y', 'qx', 'qy', 'qz', 'qw', 'vx', 'vy', 'wz')
            bad = [labels[i] for i, v in enumerate(values) if not math.isfinite(v)]
            raise NonFiniteError(
                f'odom pose/twist entries {bad}',
                tuple((i,) for i, v in enumerate(values) if not math.isfinite(v)),
            )
        norm = math.sqrt(o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w)
        if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
            raise MessageError(f'odom: orientation quaternion has norm {norm:.6f}, expected 1')
        theta = yaw_from_quaternion(o.x / norm, o.y / norm, o.z / norm, o.w / norm)
        c, s = math.cos(theta), math.sin(theta)
        q = np.array((p.x, p.y, theta))
        q_dot = np.array((c * lin.x - s * lin.y, s * lin.x + c * lin.y, ang.z))
        q.flags.writeable = False
        q_dot.flags.writeable = False
        return OdomSample(stamp_to_seconds(msg.header.stamp), q, q_dot)


def robot_state_from(joints: JointSample, odom: OdomSample) -> RobotState:
    """Combine a joint sample and an odometry sample into a :class:`RobotState`.

    The state's stamp is the joint state's stamp (the one the commands carry).
    """
    return RobotState(
        stamp=joints.stamp,
        q=np.concatenate((odom.q_platform, joints.arm_position)),
        q_dot=np.concatenate((odom.q_dot_platform, joints.arm_velocity)),
        steering_angles=joints.steering_angles,
        wheel_rates=joints.wheel_rates,
        arm_efforts=joints.arm_effort,
    )


def check_command_finite(command: WholeBodyCommand) -> None:
    """Raise NonFiniteError if any entry of ``command`` is NaN or infinite.

    :class:`WholeBodyCommand` already refuses non-finite values when built;
    this is the last check before anything is published. Fast path: the sum
    of all entries is finite exactly when every entry is (an overflow to
    infinity of finite entries counts as non-finite, which is also refused).
    """
    total = (float(command.steering_angles.sum()) + float(command.steering_rates.sum())
             + float(command.wheel_torques.sum()) + float(command.wheel_rates.sum())
             + float(command.arm_torques.sum()))
    if math.isfinite(total):
        return
    for name in ('steering_angles', 'steering_rates', 'wheel_torques', 'wheel_rates',
                 'arm_torques'):
        a = getattr(command, name)
        if not np.isfinite(a).all():
            bad_index = np.flatnonzero(~np.isfinite(a))
            raise NonFiniteError(f'command.{name}', tuple((int(i),) for i in bad_index))
    raise NonFiniteError('command (sum overflows)', ())


class CommandMessages:
    """Preallocated steering, wheel and arm command messages, refilled every cycle.

    Args:
        steering_cls: rover_wbc_msgs/msg/SteeringCommand class.
        wheel_cls: rover_wbc_msgs/msg/WheelCommand class.
        arm_cls: rover_wbc_msgs/msg/ArmTorqueCommand class.
    """

    def __init__(self, steering_cls, wheel_cls, arm_cls) -> None:
        self.steering = steering_cls()
        self.steering.joint_names = list(STEER_JOINTS)
        self.wheel = wheel_cls()
        self.wheel.joint_names = list(DRIVE_JOINTS)
        self.arm = arm_cls()
        self.arm.joint_names = list(ARM_JOINTS)
        self._mode_torque = wheel_cls.MODE_TORQUE
        self._mode_velocity = wheel_cls.MODE_VELOCITY

    def fill(self, command: WholeBodyCommand, stamp) -> tuple:
        """Write ``command`` into the three messages, stamped ``stamp``; return them.

        Args:
            command: The command to send (checked finite).
            stamp: builtin_interfaces/Time of the joint state the command acts on.

        Raises:
            NonFiniteError: If the command holds a non-finite value.
        """
        check_command_finite(command)
        for msg in (self.steering, self.wheel, self.arm):
            msg.header.stamp = stamp
        self.steering.position = command.steering_angles.tolist()
        self.steering.velocity = command.steering_rates.tolist()
        self.wheel.mode = (
            self._mode_torque if command.platform_mode is PlatformMode.TORQUE
            else self._mode_velocity
        )
        self.wheel.torque = command.wheel_torques.tolist()
        self.wheel.velocity = command.wheel_rates.tolist()
        self.arm.effort = command.arm_torques.tolist()
        return self.steering, self.wheel, self.arm


def pose_from_matrix(T: np.ndarray, pose) -> None:
    """Write the homogeneous transform ``T`` (4, 4) into geometry_msgs/Pose ``pose`` in place."""
    R = T[:3, :3]
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in T[:3, 3])
    x, y, z, w = (float(v) for v in quaternion_from_rotation(R))
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = x, y, z, w


def matrix_from_pose(pose, what: str = 'pose') -> np.ndarray:
    """Return geometry_msgs/Pose ``pose`` as a homogeneous transform (4, 4).

    Raises:
        NonFiniteError: If a position or quaternion entry is not finite.
        MessageError: If the quaternion is not of unit norm (within 1e-3).
    """
    p, o = pose.position, pose.orientation
    values = (p.x, p.y, p.z, o.x, o.y, o.z, o.w)
    if not all(math.isfinite(v) for v in values):
        raise NonFiniteError(
            what, tuple((i,) for i, v in enumerate(values) if not math.isfinite(v))
        )
    norm = math.sqrt(o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w)
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise MessageError(f'{what}: orientation quaternion has norm {norm:.6f}, expected 1')
    x, y, z, w = o.x / norm, o.y / norm, o.z / norm, o.w / norm
    T = np.eye(4)
    T[:3, :3] = (
        (1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )
    T[:3, 3] = (p.x, p.y, p.z)
    return T


_PHASE_CODES = {'tracking': 0, 'regulation': 1, 'hold': 2, 'stopped': 3}
_PLATFORM_CODES = {PlatformMode.TORQUE: 0, PlatformMode.VELOCITY: 1}
_CONTROL_CODES = {'task': 0, 'joint': 1}
_DIAG_SCALARS = ('V', 'V_kin', 'V_pot', 'V_ns', 'beta_ref', 'kappa_ref', 'v_ref', 'beta',
                 'kappa', 'v')


def diagnostics_finite(diag) -> bool:
    """Whether every number of a ControllerDiagnostics that goes into a message is finite.

    One sum over all entries (finite exactly when every entry is, overflow aside).
    """
    total = (float(diag.x_tilde.sum()) + float(diag.q_tilde.sum()) + float(diag.s.sum())
             + float(diag.T_odom_ee.sum()) + float(diag.T_odom_ee_des.sum()))
    for name in _DIAG_SCALARS:
        total += getattr(diag, name)
    return math.isfinite(total)


def fill_controller_state(msg, diag, timing, stamp, phase=None, platform_mode=None) -> None:
    """Write diagnostics and loop timing into a rover_wbc_msgs/ControllerState in place.

    Args:
        msg: The ControllerState message to fill.
        diag: The cycle's ControllerDiagnostics, or None (node safe stop
            without a controller step: the error fields are zero).
        timing: A :class:`~rover_wbc.nodes.loop_timing.TimingSummary`.
        stamp: builtin_interfaces/Time of the state acted on.
        phase: Phase to report instead of ``diag.phase`` (e.g. Phase.STOPPED).
        platform_mode: Platform mode to report when ``diag`` is None.
    """
    msg.header.stamp = stamp
    phase = phase if phase is not None else (diag.phase if diag is not None else None)
    msg.phase = _PHASE_CODES[phase.value] if phase is not None else _PHASE_CODES['stopped']
    if diag is not None:
        msg.platform_mode = _PLATFORM_CODES[diag.platform_mode]
        msg.control_mode = _CONTROL_CODES[diag.control_mode.value]
        msg.task_error = diag.x_tilde
        msg.joint_error = diag.q_tilde
        msg.velocity_error = diag.s
        msg.lyapunov = diag.V
        msg.lyapunov_kinetic = diag.V_kin
        msg.lyapunov_potential = diag.V_pot
        msg.lyapunov_null_space = diag.V_ns
        msg.beta_ref = diag.beta_ref
        msg.kappa_ref = diag.kappa_ref
        msg.v_ref = diag.v_ref
        msg.beta = diag.beta
        msg.kappa = diag.kappa
        msg.v = diag.v
        pose_from_matrix(diag.T_odom_ee, msg.ee_pose)
        pose_from_matrix(diag.T_odom_ee_des, msg.ee_pose_desired)
        msg.torque_saturated = diag.saturated_torque
        msg.v_ref_saturated = diag.saturated_v_ref
        msg.kappa_saturated = diag.saturated_kappa
        msg.steering_rate_saturated = diag.saturated_steering_rate
    else:
        if platform_mode is not None:
            msg.platform_mode = _PLATFORM_CODES[platform_mode]
        msg.task_error = np.zeros(6)
        msg.joint_error = np.zeros(9)
        msg.velocity_error = np.zeros(7)
        msg.lyapunov = msg.lyapunov_kinetic = msg.lyapunov_potential = 0.0
        msg.lyapunov_null_space = 0.0
        msg.beta_ref = msg.kappa_ref = msg.v_ref = 0.0
        msg.torque_saturated = msg.v_ref_saturated = False
        msg.kappa_saturated = msg.steering_rate_saturated = False
    msg.period_p50 = timing.period_p50
    msg.period_p99 = timing.period_p99
    msg.period_max = timing.period_max
    msg.compute_p50 = timing.compute_p50
    msg.compute_p99 = timing.compute_p99
    msg.overruns = timing.overruns
    msg.cycles = timing.cycles
