"""The value a task-space trajectory gives the controller at one instant."""

from __future__ import annotations

import dataclasses

import numpy as np

from rover_wbc.exceptions import TrajectoryError, check_matrix, check_scalar, check_vector
from rover_wbc.trajectories.so3 import check_rotation


@dataclasses.dataclass(frozen=True, eq=False)
class TaskReference:
    """Desired end-effector motion at time ``t`` (x_des, x_des_dot, x_des_ddot of eq. 37-40).

    All arrays are read-only float64.

    Attributes:
        t: Time of the sample [s].
        T_odom_ee: Desired end-effector pose (4, 4) in the trajectory frame (odom).
        twist_odom: Desired twist (6,): linear velocity of the end-effector origin
            [m/s] then angular velocity [rad/s], both in odom axes.
        accel_odom: Time derivative of ``twist_odom`` (6,) [m/s^2, rad/s^2]
            (classical, not spatial, acceleration).
        q_y: Desired null-space joint positions (k,) [rad] (eq. 45-53), or None.
        q_y_dot: Their rates (k,) [rad/s], or None.
        q_y_ddot: Their accelerations (k,) [rad/s^2], or None.
        stopped: True once ``t`` >= the trajectory's end time; then the twist and
            acceleration are exactly zero and the pose is the final pose.
    """

    t: float
    T_odom_ee: np.ndarray
    twist_odom: np.ndarray
    accel_odom: np.ndarray
    q_y: np.ndarray | None = None
    q_y_dot: np.ndarray | None = None
    q_y_ddot: np.ndarray | None = None
    stopped: bool = False

    def __post_init__(self) -> None:
        """Validate shapes, finiteness and the rotation; store read-only copies."""
        try:
            t = check_scalar('t', self.t)
            T = check_matrix('T_odom_ee', self.T_odom_ee, (4, 4))
            twist = check_vector('twist_odom', self.twist_odom, 6)
            accel = check_vector('accel_odom', self.accel_odom, 6)
        except ValueError as exc:
            raise TrajectoryError(f'TaskReference: {exc}') from exc
        check_rotation('TaskReference.T_odom_ee', T[:3, :3])
        if np.max(np.abs(T[3] - (0.0, 0.0, 0.0, 1.0))) > 1e-9:
            raise TrajectoryError('TaskReference.T_odom_ee: last row must be (0, 0, 0, 1)')
        object.__setattr__(self, 't', t)
        object.__setattr__(self, 'T_odom_ee', T)
        object.__setattr__(self, 'twist_odom', twist)
        object.__setattr__(self, 'accel_odom', accel)
        if self.q_y is None:
            if self.q_y_dot is not None or self.q_y_ddot is not None:
                raise TrajectoryError('TaskReference: q_y_dot/q_y_ddot given without q_y')
        else:
            k = np.size(self.q_y)
            zeros = np.zeros(k)
            try:
                q = check_vector('q_y', self.q_y, k)
                qd = check_vector('q_y_dot', zeros if self.q_y_dot is None else self.q_y_dot, k)
                qdd = check_vector(
                    'q_y_ddot', zeros if self.q_y_ddot is None else self.q_y_ddot, k
                )
            except ValueError as exc:
                raise TrajectoryError(f'TaskReference: {exc}') from exc
            object.__setattr__(self, 'q_y', q)
            object.__setattr__(self, 'q_y_dot', qd)
            object.__setattr__(self, 'q_y_ddot', qdd)
        object.__setattr__(self, 'stopped', bool(self.stopped))

    @classmethod
    def _unchecked(cls, t, T, twist, accel, q_y, q_y_dot, q_y_ddot, stopped) -> TaskReference:
        """Build without validation (hot path; the caller passes fresh float arrays)."""
        ref = object.__new__(cls)
        for value in (T, twist, accel):
            value.flags.writeable = False
        if q_y is not None:
            for value in (q_y, q_y_dot, q_y_ddot):
                value.flags.writeable = False
        ref.__dict__.update(
            t=float(t), T_odom_ee=T, twist_odom=twist, accel_odom=accel, q_y=q_y,
            q_y_dot=q_y_dot, q_y_ddot=q_y_ddot, stopped=stopped,
        )
        return ref

    @classmethod
    def at_rest(cls, t: float, T_odom_ee, q_y=None) -> TaskReference:
        """Return a reference holding ``T_odom_ee`` (and ``q_y``) with zero velocity."""
        return cls(
            t=t,
            T_odom_ee=T_odom_ee,
            twist_odom=np.zeros(6),
            accel_odom=np.zeros(6),
            q_y=q_y,
            q_y_dot=None if q_y is None else np.zeros(np.size(q_y)),
            q_y_ddot=None if q_y is None else np.zeros(np.size(q_y)),
        )

    @property
    def position(self) -> np.ndarray:
        """Desired end-effector position (3,) [m] in odom."""
        return self.T_odom_ee[:3, 3]

    @property
    def rotation(self) -> np.ndarray:
        """Desired end-effector orientation (3, 3) in odom."""
        return self.T_odom_ee[:3, :3]
