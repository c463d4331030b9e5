"""Trajectories of the 9 generalized coordinates q = (x, y, θ, η1..η6) (q_des(t) of eq. 10-11)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.names import GENERALIZED_COORDS, ODOM_FRAME
from rover_wbc.trajectories.joint_reference import N_Q, JointReference
from rover_wbc.trajectories.spline import (
    HermiteSpline,
    check_knot_array,
    check_times,
    interior_accelerations,
)
from rover_wbc.trajectories.task_trajectory import CONTINUOUS_ARM_JOINTS
from rover_wbc.trajectories.trajectory import (
    Trajectory,
    check_frame,
    check_limit_value,
    raise_if_exceeds,
)

WRAPPED_COORDS = (2,) + tuple(2 + j for j in CONTINUOUS_ARM_JOINTS)
"""Indices in q of the angles without limits (θ and the continuous arm joints 1, 4, 5, 6)."""


def reorder_columns(name: str, values, names: Sequence[str]) -> np.ndarray | None:
    """Return ``values`` (N, 9) with columns permuted from ``names`` to GENERALIZED_COORDS."""
    if values is None:
        return None
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TrajectoryError(f'{name}: not a numeric (N, {N_Q}) array ({exc})') from exc
    if arr.ndim != 2 or arr.shape[1] != N_Q:
        raise TrajectoryError(f'{name}: expected shape (N, {N_Q}), got {arr.shape}')
    return arr[:, [list(names).index(c) for c in GENERALIZED_COORDS]]


def check_names(names) -> tuple[str, ...]:
    """Return the coordinate names if they are a permutation of GENERALIZED_COORDS.

    Raises:
        TrajectoryError: Naming the missing, unknown or repeated names.
    """
    try:
        names = tuple(str(n) for n in names)
    except TypeError as exc:
        raise TrajectoryError(f'names: expected a sequence of strings, got {names!r}') from exc
    unknown = [n for n in names if n not in GENERALIZED_COORDS]
    missing = [n for n in GENERALIZED_COORDS if n not in names]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if unknown or missing or repeated:
        parts = []
        if unknown:
            parts.append(f'unknown {unknown}')
        if missing:
            parts.append(f'missing {missing}')
        if repeated:
            parts.append(f'repeated {repeated}')
        raise TrajectoryError(
            f'names: must be the 9 generalized coordinates {GENERALIZED_COORDS}; '
            + ', '.join(parts)
        )
    return names


class JointTrajectory(Trajectory):
    """C² trajectory of q = (x, y, θ, η1..η6) through waypoints.

    Positions are interpolated by a C² cubic spline (clamped, zero end
    velocities unless given, or natural) or, when ``velocities`` are given,
    by quintic Hermite segments matching the waypoint velocities and
    accelerations. With ``unwrap=True`` (default) the angles without limits
    (θ and arm joints 1, 4, 5, 6) are unwrapped so consecutive waypoints
    differ by at most π; joints 2 and 3 (limited ranges) are taken literally.
    Platform x, y, θ are in ``frame_id`` (odom).
    """

    def __init__(
        self,
        times,
        positions,
        *,
        velocities=None,
        accelerations=None,
        names: Sequence[str] = GENERALIZED_COORDS,
        hold_final: bool = True,
        frame_id: str = ODOM_FRAME,
        allowed_frames: Sequence[str] = (ODOM_FRAME,),
        boundary: str = 'clamped',
        start_velocity=None,
        end_velocity=None,
        unwrap: bool = True,
    ) -> None:
        """Build the trajectory from waypoints.

        Args:
            times: Waypoint times (N,) [s], N >= 2, strictly increasing.
            positions: Waypoint coordinates (N, 9) [m, rad], columns in the
                order of ``names``.
            velocities: Optional waypoint rates (N, 9); quintic Hermite when given.
            accelerations: Optional waypoint accelerations (N, 9); needs
                ``velocities``. Without them interior accelerations are
                estimated (weighted central differences), end ones are zero.
            names: Column names, a permutation of GENERALIZED_COORDS.
            hold_final: Stored for the controller: regulate the final value.
            frame_id: Frame of the platform pose.
            allowed_frames: Frames the caller accepts.
            boundary: ``'clamped'`` or ``'natural'`` cubic end conditions.
            start_velocity: Clamped rate (9,) at the first waypoint (cubic only).
            end_velocity: Clamped rate (9,) at the last waypoint (cubic only).
            unwrap: Unwrap the angles without limits between waypoints.

        Raises:
            TrajectoryError: On any invalid input, with the reason.
        """
        self.frame_id = check_frame(frame_id, allowed_frames)
        self.hold_final = bool(hold_final)
        self.unwrap = bool(unwrap)
        names = check_names(names)
        t = check_times('times', times)
        n = t.shape[0]
        q = check_knot_array('positions', reorder_columns('positions', positions, names), n, N_Q)
        q = q.copy()
        if self.unwrap:
            for j in WRAPPED_COORDS:
                q[:, j] = np.unwrap(q[:, j])
        if accelerations is not None and velocities is None:
            raise TrajectoryError('accelerations given without velocities')
        if velocities is None:
            order = [names.index(c) for c in GENERALIZED_COORDS]
            v0 = None if start_velocity is None else np.asarray(start_velocity, float)
            v1 = None if end_velocity is None else np.asarray(end_velocity, float)
            if v0 is not None:
                v0 = check_knot_array('start_velocity', v0.reshape(1, -1), 1, N_Q)[0][order]
            if v1 is not None:
                v1 = check_knot_array('end_velocity', v1.reshape(1, -1), 1, N_Q)[0][order]
            self._spline = HermiteSpline.cubic(t, q, boundary, v0, v1)
        else:
            if start_velocity is not None or end_velocity is not None:
                raise TrajectoryError(
                    'start_velocity/end_velocity only apply when velocities are not given'
                )
            qd = check_knot_array(
                'velocities', reorder_columns('velocities', velocities, names), n, N_Q
            )
            if accelerations is None:
                qdd = interior_accelerations(t, qd)
            else:
                qdd = check_knot_array(
                    'accelerations', reorder_columns('accelerations', accelerations, names),
                    n, N_Q,
                )
            self._spline = HermiteSpline(t, q, qd, qdd)

    def sample(self, t: float) -> JointReference:
        """Return q_des, q_des_dot, q_des_ddot at time ``t`` [s].

        Before ``start_time``: the first waypoint at rest. From ``end_time`` on:
        the last waypoint with exactly zero rates, ``stopped=True``.
        """
        t = float(t)
        s = self._spline
        if t >= s.end_time:
            return JointReference._unchecked(t, s.values[-1].copy(), np.zeros(N_Q),
                                             np.zeros(N_Q), True)
        if t < s.start_time:
            return JointReference._unchecked(t, s.values[0].copy(), np.zeros(N_Q),
                                             np.zeros(N_Q), False)
        q, qd, qdd = s.evaluate(t)
        return JointReference._unchecked(t, q, qd, qdd, False)

    def waypoints(self) -> list[JointReference]:
        """Return the knot states (q, q_dot, q_ddot at each waypoint) as references."""
        s = self._spline
        return [
            JointReference._unchecked(float(t), s.values[i].copy(), s.velocities[i].copy(),
                                      s.accelerations[i].copy(), False)
            for i, t in enumerate(s.times)
        ]

    def starting_from(
        self, reference: JointReference, min_segment: float = 0.0
    ) -> JointTrajectory:
        """Return a trajectory that starts exactly at ``reference`` (q, q_dot, q_ddot).

        Waypoints after ``reference.t + min_segment`` are kept with their rates;
        ``reference`` becomes the first waypoint, so the first (quintic) segment
        blends from the current reference without a jump. The angles without
        limits (θ, joints 1, 4, 5, 6) of the kept waypoints are all moved by the
        same multiple of 2π that brings the first of them within π of the
        reference (the reference may be unwrapped over several turns while
        the new waypoints are given in (-π, π]).

        Raises:
            TrajectoryError: If no waypoint lies after the reference time.
        """
        if not isinstance(reference, JointReference):
            raise TrajectoryError(
                f'starting_from: expected a JointReference, got {type(reference).__name__}'
            )
        keep = self._split_knots(reference.t, min_segment)
        s = self._spline
        kept = s.values[keep].copy()
        for j in WRAPPED_COORDS:
            kept[:, j] += 2.0 * np.pi * np.round((reference.q[j] - kept[0, j]) / (2.0 * np.pi))
        return JointTrajectory(
            np.concatenate(((reference.t,), s.times[keep])),
            np.vstack((reference.q, kept)),
            velocities=np.vstack((reference.q_dot, s.velocities[keep])),
            accelerations=np.vstack((reference.q_ddot, s.accelerations[keep])),
            hold_final=self.hold_final,
            frame_id=self.frame_id,
            allowed_frames=(self.frame_id,),
            unwrap=self.unwrap,
        )

    def check_limits(
        self,
        v_max: float,
        omega_max: float,
        a_max: float | None = None,
        joint_velocity_max=None,
        dt: float | None = None,
    ) -> None:
        """Raise TrajectoryError if a rate exceeds its limit.

        Args:
            v_max: Limit on the platform's translational speed |(x_dot, y_dot)| [m/s].
            omega_max: Limit on the platform's yaw rate |θ_dot| [rad/s].
            a_max: Optional limit on |(x_ddot, y_ddot)| [m/s^2].
            joint_velocity_max: Optional per-joint limits (6,) on |η_dot| [rad/s].
            dt: Sampling step [s] (default 0.01 s; the waypoints are added).

        Raises:
            TrajectoryError: Naming the quantity, its value, the time and the limit.
        """
        v_max = check_limit_value('v_max', v_max)
        omega_max = check_limit_value('omega_max', omega_max)
        a_max = check_limit_value('a_max', a_max)
        ts = self._limit_times(dt)
        _, qd, qdd = self._spline.evaluate_many(ts)
        raise_if_exceeds('platform speed', np.linalg.norm(qd[:, :2], axis=1), ts, v_max,
                         'v_max', 'm/s')
        raise_if_exceeds('platform yaw rate', np.abs(qd[:, 2]), ts, omega_max,
                         'omega_max', 'rad/s')
        raise_if_exceeds('platform acceleration', np.linalg.norm(qdd[:, :2], axis=1), ts, a_max,
                         'a_max', 'm/s^2')
        if joint_velocity_max is not None:
            lim = np.asarray(joint_velocity_max, dtype=float)
            if lim.shape != (6,) or not np.isfinite(lim).all() or np.any(lim <= 0.0):
                raise TrajectoryError(
                    f'joint_velocity_max: expected 6 positive numbers, got {joint_velocity_max!r}'
                )
            for j in range(6):
                raise_if_exceeds(f'joint {j + 1} speed', np.abs(qd[:, 3 + j]), ts, lim[j],
                                 f'joint_velocity_max[{j}]', 'rad/s')
