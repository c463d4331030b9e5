"""Goal messages to the core's trajectories, validated, with the reason on refusal.

Three goal topics (rover_wbc topic contract):

- ``task_trajectory`` (rover_wbc_msgs/TaskTrajectory) → :class:`TaskTrajectory`;
- ``joint_trajectory`` (trajectory_msgs/JointTrajectory over the 9 coordinates
  named by :data:`rover_wbc.names.GENERALIZED_COORDS`) → :class:`JointTrajectory`;
- ``goal_pose`` (geometry_msgs/PoseStamped) → a minimum-jerk
  :class:`TaskTrajectory` from the current desired end-effector pose, timed by
  :func:`minimum_duration` from the goal speed limits.

Frames: poses in the odom frame are taken as they are; poses in the base
frame are relative to the platform pose measured when the goal arrives
(``T_odom_ee = T_odom_base · T_base_ee``); any other frame is refused (there
is no tf here). Joint trajectories give the platform pose in odom (frame_id
empty or odom).

Times: a goal's ``header.stamp`` is its start time on the node clock (the
state stamps' time line); zero means "now" (the stamp of the latest state).
When the first point lies after the start, the current reference (desired
pose, or desired q) is prepended at the start, so the trajectory is defined
from now on; the controller then blends from its current reference into it
without a jump (:meth:`Trajectory.starting_from`). A goal that ends before
now is refused.

Every refusal raises a :class:`~rover_wbc.exceptions.RoverWbcError` subclass
(TrajectoryError, MessageError, NonFiniteError) whose message is the reason
the node publishes on ``goal_status``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from rover_wbc.exceptions import MessageError, NonFiniteError, TrajectoryError
from rover_wbc.names import ARM_JOINTS, BASE_FRAME, GENERALIZED_COORDS, ODOM_FRAME
from rover_wbc.nodes.message_conversion import matrix_from_pose, stamp_to_seconds
from rover_wbc.trajectories import (
    JointReference,
    JointTrajectory,
    TaskReference,
    TaskTrajectory,
    minimum_duration,
    minimum_jerk_task,
)


@dataclasses.dataclass(frozen=True)
class GoalLimits:
    """Limits a goal must respect.

    Attributes:
        ee_speed_max: End-effector linear speed, m/s.
        ee_angular_speed_max: End-effector angular speed, rad/s.
        platform_speed_max: Platform translational speed (joint goals), m/s.
        platform_yaw_rate_max: Platform yaw rate (joint goals), rad/s.
        joint_velocity_max: Arm joint rates (6,), rad/s (joint goals).
        pose_speed: Peak linear speed of a goal_pose motion, m/s.
        pose_angular_speed: Peak angular speed of a goal_pose motion, rad/s.
        pose_min_duration: Shortest goal_pose motion, s.
    """

    ee_speed_max: float
    ee_angular_speed_max: float
    platform_speed_max: float
    platform_yaw_rate_max: float
    joint_velocity_max: tuple
    pose_speed: float
    pose_angular_speed: float
    pose_min_duration: float


@dataclasses.dataclass(frozen=True)
class GoalContext:
    """What the node knows when a goal arrives.

    Attributes:
        now: Time of the latest state, s (start time of goals stamped zero).
        T_odom_base: Measured platform pose (4, 4) in odom.
        T_odom_ee_des: Current desired end-effector pose (4, 4) in odom.
        q_des: Current desired coordinates (9,) (m, rad).
        null_space_joints: The controller's null-space arm joints (1-based).
        odom_frame: Name of the odom frame.
        base_frame: Name of the base frame.
    """

    now: float
    T_odom_base: np.ndarray
    T_odom_ee_des: np.ndarray
    q_des: np.ndarray
    null_space_joints: tuple
    odom_frame: str = ODOM_FRAME
    base_frame: str = BASE_FRAME


def platform_transform(q_platform) -> np.ndarray:
    """Return T_odom_base (4, 4) of the planar platform pose (x, y, θ) (m, m, rad)."""
    x, y, theta = (float(v) for v in q_platform)
    c, s = math.cos(theta), math.sin(theta)
    T = np.eye(4)
    T[:2, :2] = ((c, -s), (s, c))
    T[0, 3], T[1, 3] = x, y
    return T


def _frame_transform(frame_id: str, context: GoalContext) -> np.ndarray:
    if frame_id == context.odom_frame:
        return np.eye(4)
    if frame_id == context.base_frame:
        return context.T_odom_base
    raise TrajectoryError(
        f'unknown frame {frame_id!r}: goals must be in {context.odom_frame!r} or '
        f'{context.base_frame!r}'
    )


def _start_time(header, context: GoalContext) -> float:
    t = stamp_to_seconds(header.stamp)
    return context.now if t == 0.0 else t


def _duration_seconds(d) -> float:
    return d.sec + d.nanosec * 1e-9


def _point_times(points, start: float, what: str) -> np.ndarray:
    rel = np.array([_duration_seconds(p.time_from_start) for p in points])
    if rel.size and rel[0] < 0.0:
        raise TrajectoryError(f'{what}: time_from_start of point 0 is negative ({rel[0]} s)')
    steps = np.diff(rel)
    if np.any(steps <= 0.0):
        k = int(np.flatnonzero(steps <= 0.0)[0]) + 1
        raise TrajectoryError(
            f'{what}: times not increasing at point {k} ({rel[k - 1]:.6g} s then {rel[k]:.6g} s)'
        )
    return start + rel


def _check_not_over(times: np.ndarray, context: GoalContext, what: str) -> None:
    if times[-1] <= context.now:
        raise TrajectoryError(
            f'{what}: ends at t={times[-1]:.4f} s, before the current time {context.now:.4f} s'
        )


def _vector(values, what: str) -> np.ndarray:
    a = np.array([values.x, values.y, values.z], dtype=float)
    if not np.isfinite(a).all():
        raise NonFiniteError(what, tuple((int(i),) for i in np.flatnonzero(~np.isfinite(a))))
    return a


def null_space_joint_numbers(names) -> tuple[int, ...]:
    """Return the 1-based arm joint numbers of arm joint names.

    Raises:
        MessageError: If a name is not an arm joint.
    """
    out = []
    for name in names:
        if name not in ARM_JOINTS:
            raise MessageError(
                f'null_space_joint_names: {name!r} is not an arm joint {ARM_JOINTS}'
            )
        out.append(ARM_JOINTS.index(name) + 1)
    return tuple(out)


def task_trajectory_from_msg(msg, context: GoalContext, limits: GoalLimits) -> TaskTrajectory:
    """Return the :class:`TaskTrajectory` of a rover_wbc_msgs/TaskTrajectory.

    Raises:
        TrajectoryError: Times not increasing, unknown frame, speeds over the
            limits, a goal in the past, inconsistent optional fields.
        NonFiniteError: A NaN or infinite pose, twist or target.
        MessageError: Bad null-space joint names or too few points.
    """
    what = 'task_trajectory'
    if not msg.points:
        raise MessageError(f'{what}: no points')
    T_odom_frame = _frame_transform(msg.header.frame_id, context)
    R_odom_frame = T_odom_frame[:3, :3]
    times = _point_times(msg.points, _start_time(msg.header, context), what)
    _check_not_over(times, context, what)
    poses = [
        T_odom_frame @ matrix_from_pose(p.pose, f'{what}.points[{k}].pose')
        for k, p in enumerate(msg.points)
    ]
    has_twist = [p.has_twist for p in msg.points]
    has_accel = [p.has_accel for p in msg.points]
    if any(has_twist) and not all(has_twist):
        raise TrajectoryError(f'{what}: has_twist must be set on all points or on none')
    if any(has_accel) and not all(has_accel):
        raise TrajectoryError(f'{what}: has_accel must be set on all points or on none')
    if all(has_accel) and not all(has_twist):
        raise TrajectoryError(f'{what}: accelerations given without twists')
    twists = accels = None
    if all(has_twist):
        twists = [
            np.concatenate((R_odom_frame @ _vector(p.twist.linear, f'{what}.points[{k}].twist'),
                            R_odom_frame @ _vector(p.twist.angular, f'{what}.points[{k}].twist')))
            for k, p in enumerate(msg.points)
        ]
    if all(has_accel):
        accels = [
            np.concatenate((R_odom_frame @ _vector(p.accel.linear, f'{what}.points[{k}].accel'),
                            R_odom_frame @ _vector(p.accel.angular, f'{what}.points[{k}].accel')))
            for k, p in enumerate(msg.points)
        ]
    joints = (
        null_space_joint_numbers(msg.null_space_joint_names)
        if msg.null_space_joint_names
        else tuple(context.null_space_joints)
    )
    if tuple(joints) != tuple(context.null_space_joints):
        raise TrajectoryError(
            f'{what}: null_space_joint_names refer to joints {joints}, the controller uses '
            f'{tuple(context.null_space_joints)} (parameter task.null_space_joints)'
        )
    sizes = {len(p.null_space_positions) for p in msg.points}
    q_y = None
    if sizes != {0}:
        if sizes != {len(joints)}:
            raise TrajectoryError(
                f'{what}: null_space_positions must have {len(joints)} entries on every point '
                f'or be empty on all, got sizes {sorted(sizes)}'
            )
        q_y = [np.asarray(p.null_space_positions, dtype=float) for p in msg.points]
        for k, row in enumerate(q_y):
            if not np.isfinite(row).all():
                raise NonFiniteError(f'{what}.points[{k}].null_space_positions',
                                     tuple((int(i),) for i in np.flatnonzero(~np.isfinite(row))))
    if times[0] > context.now or len(times) == 1:
        # Define the trajectory from now on: the current reference at rest first.
        t_first = min(context.now, times[0] - 1e-3)
        times = np.concatenate(((t_first,), times))
        poses = [context.T_odom_ee_des] + poses
        if twists is not None:
            twists = [np.zeros(6)] + twists
        if accels is not None:
            accels = [np.zeros(6)] + accels
        if q_y is not None:
            q_y = [np.array([context.q_des[2 + j] for j in joints])] + q_y
    traj = TaskTrajectory(
        times,
        poses,
        twists=twists,
        accels=accels,
        q_y=q_y,
        null_space_joints=joints,
        hold_final=msg.hold_final,
        frame_id=context.odom_frame,
        allowed_frames=(context.odom_frame,),
    )
    traj.check_limits(limits.ee_speed_max, limits.ee_angular_speed_max)
    return traj


def joint_trajectory_from_msg(msg, context: GoalContext, limits: GoalLimits) -> JointTrajectory:
    """Return the :class:`JointTrajectory` of a trajectory_msgs/JointTrajectory.

    The joint names must be the 9 generalized coordinates (any order); every
    point needs 9 positions, and 9 velocities (and accelerations) on every
    point or on none.

    Raises:
        TrajectoryError: Bad names, times not increasing, unknown frame, rates
            over the limits, a goal in the past.
        NonFiniteError: A NaN or infinite value.
        MessageError: No points, or wrong array sizes.
    """
    what = 'joint_trajectory'
    if not msg.points:
        raise MessageError(f'{what}: no points')
    if msg.header.frame_id not in ('', context.odom_frame):
        raise TrajectoryError(
            f'unknown frame {msg.header.frame_id!r}: joint trajectories give the platform pose '
            f'in {context.odom_frame!r} (or leave frame_id empty)'
        )
    names = list(msg.joint_names)
    missing = [n for n in GENERALIZED_COORDS if n not in names]
    unknown = [n for n in names if n not in GENERALIZED_COORDS]
    if missing or unknown or len(names) != len(GENERALIZED_COORDS):
        raise TrajectoryError(
            f'{what}: joint_names must be the 9 coordinates {GENERALIZED_COORDS}; missing '
            f'{missing}, unknown {unknown}'
        )
    times = _point_times(msg.points, _start_time(msg.header, context), what)
    _check_not_over(times, context, what)
    fields = {}
    for field in ('positions', 'velocities', 'accelerations'):
        sizes = {len(getattr(p, field)) for p in msg.points}
        if field == 'positions' and sizes != {9}:
            raise MessageError(f'{what}: every point needs 9 positions, got sizes {sorted(sizes)}')
        if sizes == {0}:
            continue
        if sizes != {9}:
            raise MessageError(
                f'{what}: {field} must have 9 entries on every point or none, got sizes '
                f'{sorted(sizes)}'
            )
        rows = np.array([list(getattr(p, field)) for p in msg.points], dtype=float)
        if not np.isfinite(rows).all():
            k, j = np.argwhere(~np.isfinite(rows))[0]
            raise NonFiniteError(f'{what}.points[{k}].{field}[{j}] ({names[j]})',
                                 tuple(tuple(int(i) for i in ix)
                                       for ix in np.argwhere(~np.isfinite(rows))))
        fields[field] = rows
    if 'accelerations' in fields and 'velocities' not in fields:
        raise TrajectoryError(f'{what}: accelerations given without velocities')
    positions = fields['positions']
    velocities = fields.get('velocities')
    accelerations = fields.get('accelerations')
    if times[0] > context.now or len(times) == 1:
        order = [GENERALIZED_COORDS.index(n) for n in names]
        q_now = np.asarray(context.q_des, dtype=float)[order]
        t_first = min(context.now, times[0] - 1e-3)
        times = np.concatenate(((t_first,), times))
        positions = np.vstack((q_now, positions))
        if velocities is not None:
            velocities = np.vstack((np.zeros(9), velocities))
        if accelerations is not None:
            accelerations = np.vstack((np.zeros(9), accelerations))
    traj = JointTrajectory(
        times,
        positions,
        velocities=velocities,
        accelerations=accelerations,
        names=names,
        frame_id=context.odom_frame,
        allowed_frames=(context.odom_frame,),
    )
    traj.check_limits(
        limits.platform_speed_max,
        limits.platform_yaw_rate_max,
        joint_velocity_max=limits.joint_velocity_max,
    )
    return traj


def goal_pose_trajectory(msg, context: GoalContext, limits: GoalLimits) -> TaskTrajectory:
    """Return the minimum-jerk motion from the current desired pose to a PoseStamped goal.

    The duration is the shortest that keeps the peak speeds at
    ``limits.pose_speed`` / ``limits.pose_angular_speed`` (and at least
    ``limits.pose_min_duration``); the motion starts at the goal's stamp (zero:
    now) and ends in regulation of the goal pose.

    Raises:
        TrajectoryError: Unknown frame, or a motion over the task limits.
        NonFiniteError, MessageError: A NaN pose or a bad quaternion.
    """
    T_goal = _frame_transform(msg.header.frame_id, context) @ matrix_from_pose(
        msg.pose, 'goal_pose.pose'
    )
    t0 = max(_start_time(msg.header, context), context.now)
    duration = minimum_duration(
        context.T_odom_ee_des,
        T_goal,
        limits.pose_speed,
        limits.pose_angular_speed,
        min_duration=limits.pose_min_duration,
    )
    traj = minimum_jerk_task(
        context.T_odom_ee_des,
        T_goal,
        duration,
        t0,
        null_space_joints=tuple(context.null_space_joints),
        hold_final=True,
        frame_id=context.odom_frame,
        allowed_frames=(context.odom_frame,),
    )
    traj.check_limits(limits.ee_speed_max, limits.ee_angular_speed_max)
    return traj


def blend_from_reference(trajectory, reference, limits: GoalLimits):
    """Return ``trajectory`` re-started at the controller's current ``reference``, limits checked.

    The first segment becomes a quintic from the reference's value, rate and
    acceleration into the rest of the trajectory
    (:meth:`Trajectory.starting_from`), so a new goal starts without a jump
    even while the robot moves. The blended trajectory is what will run, so
    the limits are checked again on it.

    Args:
        trajectory: A TaskTrajectory or JointTrajectory (absolute times).
        reference: The controller's current TaskReference or JointReference
            (None: the trajectory is returned unchanged).
        limits: The goal limits.

    Raises:
        TrajectoryError: No waypoint after the reference time, or the blend
            exceeds a limit.
    """
    if isinstance(trajectory, TaskTrajectory) and isinstance(reference, TaskReference):
        out = trajectory.starting_from(reference)
        out.check_limits(limits.ee_speed_max, limits.ee_angular_speed_max)
        return out
    if isinstance(trajectory, JointTrajectory) and isinstance(reference, JointReference):
        out = trajectory.starting_from(reference)
        out.check_limits(limits.platform_speed_max, limits.platform_yaw_rate_max,
                         joint_velocity_max=limits.joint_velocity_max)
        return out
    return trajectory
