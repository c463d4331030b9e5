"""End-effector pose trajectories in the odom frame (the x_des(t) of eq. 37-40)."""

from __future__ import annotations

from collections.abc import Sequence
import math

import numpy as np

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.names import ODOM_FRAME
from rover_wbc.trajectories.so3 import (
    angular_to_rate,
    angular_to_rates_many,
    check_rotation,
    log3,
    nearest_equivalent,
    quaternion_xyzw_to_matrix,
    rate_to_angular,
    rates_to_angular_many,
)
from rover_wbc.trajectories.spline import (
    HermiteSpline,
    check_knot_array,
    check_times,
    interior_accelerations,
)
from rover_wbc.trajectories.task_reference import TaskReference
from rover_wbc.trajectories.trajectory import (
    Trajectory,
    check_frame,
    check_limit_value,
    raise_if_exceeds,
)

DEFAULT_NULL_SPACE_JOINTS = (4, 5, 6)
"""Arm joints (1-based) used as null-space coordinates q_y by default (paper, Exp. 2)."""
CONTINUOUS_ARM_JOINTS = (1, 4, 5, 6)
"""Arm joints (1-based) without limits; their targets are unwrapped between waypoints."""
MAX_CHART_ANGLE = 2.0 * math.pi - 0.2
"""Largest rotation [rad] of a waypoint relative to the first one (chart singularity at 2 pi)."""
_LAST_ROW = np.array((0.0, 0.0, 0.0, 1.0))


def check_null_space_joints(joints) -> tuple[int, ...]:
    """Return the null-space joint numbers (1-based arm joints) as a tuple of ints.

    Raises:
        TrajectoryError: If they are not distinct integers in 1..6.
    """
    try:
        joints = list(joints)
        out = tuple(int(j) for j in joints)
    except (TypeError, ValueError) as exc:
        msg = f'null_space_joints: expected integers 1..6, got {joints!r}'
        raise TrajectoryError(msg) from exc
    if any(j != jj for j, jj in zip(out, joints, strict=True)) or any(
        not 1 <= j <= 6 for j in out
    ):
        raise TrajectoryError(f'null_space_joints: expected integers 1..6, got {joints!r}')
    if len(set(out)) != len(out):
        raise TrajectoryError(f'null_space_joints: joints repeat in {joints!r}')
    return out


def check_poses(name: str, poses, n: int | None = None) -> np.ndarray:
    """Return ``poses`` as an array (N, 4, 4) of rigid transforms with exact rotations.

    Raises:
        TrajectoryError: On a bad shape, non-finite entries, a bad last row or a
            rotation that is not orthonormal (naming the waypoint).
    """
    try:
        P = np.array(poses, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TrajectoryError(f'{name}: not a numeric array of 4x4 poses ({exc})') from exc
    if P.ndim != 3 or P.shape[1:] != (4, 4) or (n is not None and P.shape[0] != n):
        want = f'({n}, 4, 4)' if n is not None else '(N, 4, 4)'
        raise TrajectoryError(f'{name}: expected shape {want}, got {P.shape}')
    bad = np.flatnonzero(~np.isfinite(P).all(axis=(1, 2)))
    if bad.size:
        raise TrajectoryError(f'{name}[{bad[0]}]: pose holds non-finite entries')
    bad = np.flatnonzero(np.max(np.abs(P[:, 3] - _LAST_ROW), axis=1) > 1e-9)
    if bad.size:
        k = int(bad[0])
        raise TrajectoryError(f'{name}[{k}]: last row must be (0, 0, 0, 1), got {P[k, 3]}')
    R = P[:, :3, :3]
    err = np.max(np.abs(np.einsum('nji,njk->nik', R, R) - np.eye(3)), axis=(1, 2))
    bad = np.flatnonzero((err > 1e-6) | (np.linalg.det(R) <= 0.0))
    if bad.size:
        k = int(bad[0])
        check_rotation(f'{name}[{k}]', R[k])  # raises with the reason
    U, _, Vt = np.linalg.svd(R)
    P[:, :3, :3] = U @ Vt
    return P


class TaskTrajectory(Trajectory):
    """End-effector pose over time, C² in position and orientation, with optional q_y.

    Interpolation (see docs/trajectories.md):

    - Position: a C² cubic spline in time through the waypoint positions
      (clamped: end velocities ``start_twist[:3]``/``end_twist[:3]``, zero by
      default; or natural), or, when ``twists`` are given, quintic Hermite
      segments matching the waypoint velocities and accelerations.
    - Orientation: ``R(t) = R_0 exp([r(t)]x)`` where ``R_0`` is the first
      waypoint's rotation and ``r(t)`` (3,) is interpolated exactly like the
      position through the waypoint rotation vectors ``r_k = log(R_0^T R_k)``
      (unwrapped so consecutive waypoints differ by the shortest rotation).
      ``exp`` is smooth, so R(t) is C²; the angular velocity and acceleration
      are ``omega = R_0 J_l(r) r_dot``, ``alpha = R_0 (J_l r_ddot + J_l_dot r_dot)``
      with the SO(3) left Jacobian J_l (exact, not finite differences).
      Waypoint twists map to ``r_dot = J_l^-1 R_0^T omega`` (and likewise alpha).
    - Null-space targets q_y: like the position (cubic, or quintic Hermite
      when ``q_y_dot`` is given); continuous joints (1, 4, 5, 6) are unwrapped.

    Before ``start_time`` the sample is the first pose at rest; from
    ``end_time`` on it is exactly the last pose with zero twist and
    ``stopped=True``.
    """

    def __init__(
        self,
        times,
        poses,
        *,
        twists=None,
        accels=None,
        q_y=None,
        q_y_dot=None,
        q_y_ddot=None,
        null_space_joints: Sequence[int] = DEFAULT_NULL_SPACE_JOINTS,
        hold_final: bool = True,
        frame_id: str = ODOM_FRAME,
        allowed_frames: Sequence[str] = (ODOM_FRAME,),
        boundary: str = 'clamped',
        start_twist=None,
        end_twist=None,
    ) -> None:
        """Build the trajectory from waypoints.

        Args:
            times: Waypoint times (N,) [s], N >= 2, strictly increasing.
            poses: Waypoint poses T_frame_ee (N, 4, 4) in ``frame_id``.
            twists: Optional waypoint twists (N, 6) [m/s, rad/s] (linear then
                angular, frame axes); switches to quintic Hermite segments.
            accels: Optional waypoint accelerations (N, 6) [m/s^2, rad/s^2]
                (time derivatives of the twists); needs ``twists``. Without
                them interior accelerations are estimated from the twists
                (weighted central differences) and the end ones are zero.
            q_y: Optional null-space joint targets (N, k) [rad].
            q_y_dot: Optional null-space joint rates (N, k) [rad/s]; quintic
                Hermite for q_y when given.
            q_y_ddot: Optional null-space joint accelerations (N, k) [rad/s^2].
            null_space_joints: The k arm joints (1-based) q_y refers to.
            hold_final: Stored for the controller: regulate the final pose
                after the end (Section III.C).
            frame_id: Frame of the poses.
            allowed_frames: Frames the caller accepts; ``frame_id`` must be one.
            boundary: ``'clamped'`` or ``'natural'`` end conditions of the cubic
                splines (ignored where knot rates are given).
            start_twist: Clamped twist (6,) at the first waypoint (cubic only).
            end_twist: Clamped twist (6,) at the last waypoint (cubic only).

        Raises:
            TrajectoryError: On any invalid input, with the reason.
        """
        self.frame_id = check_frame(frame_id, allowed_frames)
        self.hold_final = bool(hold_final)
        t = check_times('times', times)
        n = t.shape[0]
        P = check_poses('poses', poses, n)
        self.null_space_joints = check_null_space_joints(null_space_joints)
        k = len(self.null_space_joints)
        if accels is not None and twists is None:
            raise TrajectoryError('accels given without twists')
        if twists is not None and (start_twist is not None or end_twist is not None):
            raise TrajectoryError('start_twist/end_twist only apply when twists are not given')
        if boundary not in ('clamped', 'natural'):
            raise TrajectoryError(f"boundary: expected 'clamped' or 'natural', got {boundary!r}")
        if boundary == 'natural' and (start_twist is not None or end_twist is not None):
            raise TrajectoryError("boundary 'natural' does not take start_twist/end_twist")

        R0 = P[0, :3, :3].copy()
        rotvecs = np.zeros((n, 3))
        for i in range(1, n):
            rotvecs[i] = nearest_equivalent(log3(R0.T @ P[i, :3, :3]), rotvecs[i - 1])
            angle = float(np.linalg.norm(rotvecs[i]))
            if angle > MAX_CHART_ANGLE:
                raise TrajectoryError(
                    f'poses[{i}]: orientation has turned {math.degrees(angle):.1f} deg from the '
                    f'first waypoint (max {math.degrees(MAX_CHART_ANGLE):.1f}); split the '
                    'trajectory'
                )
        pos = P[:, :3, 3].copy()

        if twists is None:
            v0 = w0 = v1 = w1 = None
            if boundary == 'clamped':
                tw0 = np.zeros(6) if start_twist is None else start_twist
                tw1 = np.zeros(6) if end_twist is None else end_twist
                tw0 = check_knot_array('start_twist', np.reshape(tw0, (1, -1)), 1, 6)[0]
                tw1 = check_knot_array('end_twist', np.reshape(tw1, (1, -1)), 1, 6)[0]
                v0, v1 = tw0[:3], tw1[:3]
                w0, _ = angular_to_rate(R0, rotvecs[0], tw0[3:], np.zeros(3))
                w1, _ = angular_to_rate(R0, rotvecs[-1], tw1[3:], np.zeros(3))
                v0 = np.concatenate((v0, w0))
                v1 = np.concatenate((v1, w1))
            cub = HermiteSpline.cubic(t, np.hstack((pos, rotvecs)), boundary, v0, v1)
            x_val, x_vel, x_acc = cub.values, cub.velocities, cub.accelerations
        else:
            tw = check_knot_array('twists', twists, n, 6)
            ac = interior_accelerations(t, tw) if accels is None else check_knot_array(
                'accels', accels, n, 6
            )
            r_dot, r_ddot = angular_to_rates_many(R0, rotvecs, tw[:, 3:], ac[:, 3:])
            x_val = np.hstack((pos, rotvecs))
            x_vel = np.hstack((tw[:, :3], r_dot))
            x_acc = np.hstack((ac[:, :3], r_ddot))

        if q_y is None:
            if q_y_dot is not None or q_y_ddot is not None:
                raise TrajectoryError('q_y_dot/q_y_ddot given without q_y')
            y_val = y_vel = y_acc = np.zeros((n, 0))
            self._has_q_y = False
        else:
            y_val = check_knot_array('q_y', q_y, n, k).copy()
            for j, joint in enumerate(self.null_space_joints):
                if joint in CONTINUOUS_ARM_JOINTS:
                    y_val[:, j] = np.unwrap(y_val[:, j])
            if q_y_dot is None:
                if q_y_ddot is not None:
                    raise TrajectoryError('q_y_ddot given without q_y_dot')
                cub = HermiteSpline.cubic(t, y_val, boundary)
                y_vel, y_acc = cub.velocities, cub.accelerations
            else:
                y_vel = check_knot_array('q_y_dot', q_y_dot, n, k)
                y_acc = interior_accelerations(t, y_vel) if q_y_ddot is None else (
                    check_knot_array('q_y_ddot', q_y_ddot, n, k)
                )
            self._has_q_y = True

        self._R0 = R0
        self._spline = HermiteSpline(
            t, np.hstack((x_val, y_val)), np.hstack((x_vel, y_vel)), np.hstack((x_acc, y_acc))
        )
        self._T_start = P[0]
        self._T_final = P[-1]
        for a in (self._R0, self._T_start, self._T_final):
            a.flags.writeable = False

    @classmethod
    def from_positions_quaternions(cls, times, positions, quaternions_xyzw, **kwargs):
        """Build from positions (N, 3) [m] and unit quaternions (N, 4) ``(x, y, z, w)``.

        The form a geometry_msgs/Pose carries; ``kwargs`` are those of the
        constructor (twists, q_y, frame_id, allowed_frames, ...).

        Raises:
            TrajectoryError: On bad shapes, non-finite values or non-unit quaternions.
        """
        t = check_times('times', times)
        n = t.shape[0]
        p = check_knot_array('positions', positions, n, 3)
        q = check_knot_array('quaternions_xyzw', quaternions_xyzw, n, 4)
        poses = np.zeros((n, 4, 4))
        for i in range(n):
            poses[i, :3, :3] = quaternion_xyzw_to_matrix(q[i], name=f'quaternions_xyzw[{i}]')
        poses[:, :3, 3] = p
        poses[:, 3, 3] = 1.0
        return cls(t, poses, **kwargs)

    # ------------------------------------------------------------------ sampling

    @property
    def has_null_space(self) -> bool:
        """Whether the trajectory carries null-space targets q_y."""
        return self._has_q_y

    @property
    def T_start(self) -> np.ndarray:
        """First waypoint pose (4, 4), read-only."""
        return self._T_start

    @property
    def T_final(self) -> np.ndarray:
        """Last waypoint pose (4, 4), read-only; the pose held after the end."""
        return self._T_final

    def _at_rest(self, t: float, T: np.ndarray, at_end: bool) -> TaskReference:
        q_y = q_d = q_dd = None
        if self._has_q_y:
            s = self._spline
            q_y = (s.values[-1] if at_end else s.values[0])[6:].copy()
            q_d = np.zeros(q_y.shape[0])
            q_dd = np.zeros(q_y.shape[0])
        return TaskReference._unchecked(
            t, T.copy(), np.zeros(6), np.zeros(6), q_y, q_d, q_dd, at_end
        )

    def _evaluate(self, t: float) -> TaskReference:
        """Evaluate the spline at ``t`` (clamped to the knots), ignoring the stop rule."""
        val, vel, acc = self._spline.evaluate(t)
        R, omega, alpha = rate_to_angular(self._R0, val[3:6], vel[3:6], acc[3:6])
        T = np.empty((4, 4))
        T[:3, :3] = R
        T[:3, 3] = val[:3]
        T[3] = _LAST_ROW
        twist = np.concatenate((vel[:3], omega))
        accel = np.concatenate((acc[:3], alpha))
        if self._has_q_y:
            return TaskReference._unchecked(
                t, T, twist, accel, val[6:], vel[6:], acc[6:], False
            )
        return TaskReference._unchecked(t, T, twist, accel, None, None, None, False)

    def sample(self, t: float) -> TaskReference:
        """Return the desired end-effector motion at time ``t`` [s].

        Before ``start_time``: the first pose at rest. From ``end_time`` on: the
        final pose with exactly zero twist and acceleration, ``stopped=True``.
        """
        t = float(t)
        if t >= self._spline.end_time:
            return self._at_rest(t, self._T_final, True)
        if t < self._spline.start_time:
            return self._at_rest(t, self._T_start, False)
        return self._evaluate(t)

    def waypoints(self) -> list[TaskReference]:
        """Return the knot states (pose, twist, acceleration, q_y) as references.

        The last one is the final pose with the spline's end rates (zero unless
        the trajectory was built with a non-zero end twist).
        """
        out = [self._evaluate(float(t)) for t in self.times]
        last = out[-1]
        out[-1] = TaskReference._unchecked(
            last.t, self._T_final.copy(), last.twist_odom.copy(), last.accel_odom.copy(),
            None if last.q_y is None else last.q_y.copy(),
            None if last.q_y_dot is None else last.q_y_dot.copy(),
            None if last.q_y_ddot is None else last.q_y_ddot.copy(),
            False,
        )
        out[0] = TaskReference._unchecked(
            out[0].t, self._T_start.copy(), out[0].twist_odom.copy(), out[0].accel_odom.copy(),
            None if out[0].q_y is None else out[0].q_y.copy(),
            None if out[0].q_y_dot is None else out[0].q_y_dot.copy(),
            None if out[0].q_y_ddot is None else out[0].q_y_ddot.copy(),
            False,
        )
        return out

    # ------------------------------------------------------------- re-timing

    def starting_from(self, reference: TaskReference, min_segment: float = 0.0) -> TaskTrajectory:
        """Return a trajectory that starts exactly at ``reference`` (pose, twist, accel).

        The waypoints after ``reference.t + min_segment`` are kept with their
        poses, twists and accelerations; ``reference`` becomes the first
        waypoint at time ``reference.t``, so the first segment is a quintic
        that blends from the current reference into the rest without a jump in
        pose, velocity or acceleration. If ``reference`` has no q_y, the
        trajectory's own q_y at ``reference.t`` is used. Call :meth:`shifted`
        first when the waypoint times are relative (start at 0).

        Raises:
            TrajectoryError: If no waypoint lies after the reference time, or
                the reference's q_y has the wrong size.
        """
        if not isinstance(reference, TaskReference):
            raise TrajectoryError(
                f'starting_from: expected a TaskReference, got {type(reference).__name__}'
            )
        keep = self._split_knots(reference.t, min_segment)
        knots = self.waypoints()
        kept = [knots[i] for i in keep]
        times = np.concatenate(((reference.t,), self.times[keep]))
        poses = [reference.T_odom_ee] + [w.T_odom_ee for w in kept]
        twists = [reference.twist_odom] + [w.twist_odom for w in kept]
        accels = [reference.accel_odom] + [w.accel_odom for w in kept]
        kwargs = {}
        if self._has_q_y:
            k = len(self.null_space_joints)
            if reference.q_y is None:
                own = self._evaluate(min(max(reference.t, self.start_time), self.end_time))
                first = (own.q_y, own.q_y_dot, own.q_y_ddot)
            else:
                if reference.q_y.shape != (k,):
                    raise TrajectoryError(
                        f'starting_from: reference q_y has {reference.q_y.shape[0]} entries, '
                        f'the trajectory has {k} null-space joints'
                    )
                first = (reference.q_y, reference.q_y_dot, reference.q_y_ddot)
            kwargs = {
                'q_y': [first[0]] + [w.q_y for w in kept],
                'q_y_dot': [first[1]] + [w.q_y_dot for w in kept],
                'q_y_ddot': [first[2]] + [w.q_y_ddot for w in kept],
            }
        return TaskTrajectory(
            times,
            poses,
            twists=twists,
            accels=accels,
            null_space_joints=self.null_space_joints,
            hold_final=self.hold_final,
            frame_id=self.frame_id,
            allowed_frames=(self.frame_id,),
            **kwargs,
        )

    # ----------------------------------------------------------------- limits

    def check_limits(
        self,
        v_max: float,
        omega_max: float,
        a_max: float | None = None,
        alpha_max: float | None = None,
        dt: float | None = None,
    ) -> None:
        """Raise TrajectoryError if a speed or acceleration exceeds its limit.

        Samples the trajectory on a grid of step ``dt`` (default 0.01 s) plus
        every waypoint.

        Args:
            v_max: Limit on the linear speed |v| of the end effector [m/s].
            omega_max: Limit on the angular speed |omega| [rad/s].
            a_max: Optional limit on the linear acceleration norm [m/s^2].
            alpha_max: Optional limit on the angular acceleration norm [rad/s^2].
            dt: Sampling step [s].

        Raises:
            TrajectoryError: Naming the quantity, its value, the time and the limit.
        """
        v_max = check_limit_value('v_max', v_max)
        omega_max = check_limit_value('omega_max', omega_max)
        a_max = check_limit_value('a_max', a_max)
        alpha_max = check_limit_value('alpha_max', alpha_max)
        ts = self._limit_times(dt)
        val, vel, acc = self._spline.evaluate_many(ts)
        omega, alpha = rates_to_angular_many(val[:, 3:6], vel[:, 3:6], acc[:, 3:6])
        raise_if_exceeds('linear speed', np.linalg.norm(vel[:, :3], axis=1), ts, v_max,
                         'v_max', 'm/s')
        raise_if_exceeds('angular speed', np.linalg.norm(omega, axis=1), ts, omega_max,
                         'omega_max', 'rad/s')
        raise_if_exceeds('linear acceleration', np.linalg.norm(acc[:, :3], axis=1), ts, a_max,
                         'a_max', 'm/s^2')
        raise_if_exceeds('angular acceleration', np.linalg.norm(alpha, axis=1), ts, alpha_max,
                         'alpha_max', 'rad/s^2')
