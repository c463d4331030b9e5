"""The value a joint-space trajectory gives the controller at one instant."""

from __future__ import annotations

import dataclasses

import numpy as np

from rover_wbc.exceptions import TrajectoryError, check_scalar, check_vector

N_Q = 9
"""Number of generalized coordinates q = (x, y, θ, η1..η6)."""


@dataclasses.dataclass(frozen=True, eq=False)
class JointReference:
    """Desired generalized coordinates at time ``t`` (q_des, q_des_dot, q_des_ddot of eq. 10-11).

    Order of every array: :data:`rover_wbc.names.GENERALIZED_COORDS`
    (x [m], y [m], θ [rad] of the platform in odom, then η1..η6 [rad]).
    All arrays are read-only float64.

    Attributes:
        t: Time of the sample [s].
        q: Desired coordinates (9,).
        q_dot: Their rates (9,) [m/s, rad/s].
        q_ddot: Their accelerations (9,) [m/s^2, rad/s^2].
        stopped: True once ``t`` >= the trajectory's end time; then ``q_dot`` and
            ``q_ddot`` are exactly zero and ``q`` is the final waypoint.
    """

    t: float
    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    stopped: bool = False

    def __post_init__(self) -> None:
        """Validate shapes and finiteness; store read-only copies."""
        try:
            object.__setattr__(self, 't', check_scalar('t', self.t))
            object.__setattr__(self, 'q', check_vector('q', self.q, N_Q))
            object.__setattr__(self, 'q_dot', check_vector('q_dot', self.q_dot, N_Q))
            object.__setattr__(self, 'q_ddot', check_vector('q_ddot', self.q_ddot, N_Q))
        except ValueError as exc:
            raise TrajectoryError(f'JointReference: {exc}') from exc
        object.__setattr__(self, 'stopped', bool(self.stopped))

    @classmethod
    def _unchecked(cls, t, q, q_dot, q_ddot, stopped) -> JointReference:
        """Build without validation (hot path; the caller passes fresh float arrays)."""
        ref = object.__new__(cls)
        q.flags.writeable = False
        q_dot.flags.writeable = False
        q_ddot.flags.writeable = False
        ref.__dict__.update(t=float(t), q=q, q_dot=q_dot, q_ddot=q_ddot, stopped=stopped)
        return ref

    @classmethod
    def at_rest(cls, t: float, q) -> JointReference:
        """Return a reference holding ``q`` (9,) with zero velocity and acceleration."""
        return cls(t=t, q=q, q_dot=np.zeros(N_Q), q_ddot=np.zeros(N_Q))
