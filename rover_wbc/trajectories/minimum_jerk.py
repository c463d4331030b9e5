"""Minimum-jerk point-to-point trajectories (quintic time scaling).

The minimum-jerk motion between two rest states over a duration T follows
``s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5``, ``tau = (t - t0) / T``: zero velocity
and acceleration at both ends, peak speed ``15/8 = 1.875`` times the mean speed
(at ``tau = 1/2``) and peak acceleration ``10 / sqrt(3)`` times ``distance / T^2``
(at ``tau = 1/2 -+ sqrt(3)/6``).

A quintic Hermite segment with zero end rates is exactly this polynomial, so
the helpers below return ordinary two-waypoint :class:`TaskTrajectory` /
:class:`JointTrajectory` objects. In task space the position moves along the
straight line and the orientation along the geodesic ``R_start exp(s r)``,
``r = log(R_start^T R_goal)`` (the rotation vector of the relative rotation).
"""

from __future__ import annotations

from collections.abc import Sequence
import math

import numpy as np

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.names import ODOM_FRAME
from rover_wbc.trajectories.joint_trajectory import JointTrajectory
from rover_wbc.trajectories.so3 import log3
from rover_wbc.trajectories.task_trajectory import (
    DEFAULT_NULL_SPACE_JOINTS,
    TaskTrajectory,
    check_poses,
)
from rover_wbc.trajectories.trajectory import check_limit_value

PEAK_SPEED_FACTOR = 15.0 / 8.0
"""Peak speed of a minimum-jerk motion divided by distance / duration."""
PEAK_ACCEL_FACTOR = 10.0 / math.sqrt(3.0)
"""Peak acceleration of a minimum-jerk motion divided by distance / duration^2."""


def quintic_time_scaling(tau) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ``s, ds/dtau, d2s/dtau2`` of the minimum-jerk profile at ``tau`` (clipped)."""
    tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    t2 = tau * tau
    s = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2)
    ds = 30.0 * t2 * (1.0 - tau) ** 2
    dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
    return s, ds, dds


def _check_duration(duration) -> float:
    try:
        d = float(duration)
    except (TypeError, ValueError) as exc:
        raise TrajectoryError(f'duration: expected a positive number, got {duration!r}') from exc
    if not math.isfinite(d) or d <= 0.0:
        raise TrajectoryError(f'duration: expected a positive finite number, got {duration!r}')
    return d


def _check_t0(t0) -> float:
    t0 = float(t0)
    if not math.isfinite(t0):
        raise TrajectoryError(f't0: start time {t0} is not finite')
    return t0


def minimum_jerk_task(
    T_start,
    T_goal,
    duration: float,
    t0: float = 0.0,
    *,
    q_y_start=None,
    q_y_goal=None,
    null_space_joints: Sequence[int] = DEFAULT_NULL_SPACE_JOINTS,
    hold_final: bool = True,
    frame_id: str = ODOM_FRAME,
    allowed_frames: Sequence[str] = (ODOM_FRAME,),
) -> TaskTrajectory:
    """Return the minimum-jerk end-effector motion from ``T_start`` to ``T_goal``.

    Args:
        T_start: Start pose (4, 4) in ``frame_id``.
        T_goal: Goal pose (4, 4) in ``frame_id``.
        duration: Motion time T [s], > 0.
        t0: Start time [s].
        q_y_start: Optional null-space joint targets at the start (k,) [rad].
        q_y_goal: Optional null-space targets at the goal (k,); default: ``q_y_start``.
        null_space_joints: The k arm joints (1-based) of q_y.
        hold_final: Regulate the goal after the end (Section III.C).
        frame_id: Frame of the poses.
        allowed_frames: Frames the caller accepts.

    Raises:
        TrajectoryError: On invalid poses, duration or targets.
    """
    d = _check_duration(duration)
    t0 = _check_t0(t0)
    P = check_poses('poses (start, goal)', [T_start, T_goal])
    kwargs = {}
    if q_y_start is not None:
        q0 = np.asarray(q_y_start, dtype=float)
        q1 = q0 if q_y_goal is None else np.asarray(q_y_goal, dtype=float)
        kwargs = {
            'q_y': [q0, q1],
            'q_y_dot': np.zeros((2, np.size(q0))),
            'q_y_ddot': np.zeros((2, np.size(q0))),
        }
    elif q_y_goal is not None:
        raise TrajectoryError('q_y_goal given without q_y_start')
    return TaskTrajectory(
        (t0, t0 + d),
        P,
        twists=np.zeros((2, 6)),
        accels=np.zeros((2, 6)),
        null_space_joints=null_space_joints,
        hold_final=hold_final,
        frame_id=frame_id,
        allowed_frames=allowed_frames,
        **kwargs,
    )


def minimum_jerk_joint(
    q_start,
    q_goal,
    duration: float,
    t0: float = 0.0,
    *,
    hold_final: bool = True,
    frame_id: str = ODOM_FRAME,
    allowed_frames: Sequence[str] = (ODOM_FRAME,),
    unwrap: bool = True,
) -> JointTrajectory:
    """Return the minimum-jerk motion of q (9,) from ``q_start`` to ``q_goal``.

    Each coordinate follows ``q_start + s(tau) (q_goal - q_start)``; with
    ``unwrap`` the angles without limits take the shorter way round.

    Raises:
        TrajectoryError: On bad shapes, non-finite values or a bad duration.
    """
    d = _check_duration(duration)
    t0 = _check_t0(t0)
    return JointTrajectory(
        (t0, t0 + d),
        [q_start, q_goal],
        velocities=np.zeros((2, 9)),
        accelerations=np.zeros((2, 9)),
        hold_final=hold_final,
        frame_id=frame_id,
        allowed_frames=allowed_frames,
        unwrap=unwrap,
    )


def minimum_duration(
    T_start,
    T_goal,
    v_max: float,
    omega_max: float,
    a_max: float | None = None,
    alpha_max: float | None = None,
    min_duration: float = 0.1,
) -> float:
    """Return the shortest minimum-jerk duration [s] from ``T_start`` to ``T_goal`` within limits.

    ``T = max(1.875 d / v_max, 1.875 phi / omega_max, sqrt(5.774 d / a_max),
    sqrt(5.774 phi / alpha_max), min_duration)`` with the translation ``d`` [m]
    and the rotation angle ``phi`` [rad] between the poses.

    Args:
        T_start: Start pose (4, 4).
        T_goal: Goal pose (4, 4).
        v_max: Linear speed limit [m/s].
        omega_max: Angular speed limit [rad/s].
        a_max: Optional linear acceleration limit [m/s^2].
        alpha_max: Optional angular acceleration limit [rad/s^2].
        min_duration: Lower bound [s] (a goal equal to the start still takes this long).

    Raises:
        TrajectoryError: On invalid poses or limits.
    """
    v_max = check_limit_value('v_max', v_max)
    omega_max = check_limit_value('omega_max', omega_max)
    a_max = check_limit_value('a_max', a_max)
    alpha_max = check_limit_value('alpha_max', alpha_max)
    min_duration = check_limit_value('min_duration', min_duration)
    P = check_poses('poses (start, goal)', [T_start, T_goal])
    dist = float(np.linalg.norm(P[1, :3, 3] - P[0, :3, 3]))
    angle = float(np.linalg.norm(log3(P[0, :3, :3].T @ P[1, :3, :3])))
    candidates = [min_duration, PEAK_SPEED_FACTOR * dist / v_max,
                  PEAK_SPEED_FACTOR * angle / omega_max]
    if a_max is not None:
        candidates.append(math.sqrt(PEAK_ACCEL_FACTOR * dist / a_max))
    if alpha_max is not None:
        candidates.append(math.sqrt(PEAK_ACCEL_FACTOR * angle / alpha_max))
    return max(candidates)
