"""Abstract base of the time-parameterised references (task space and joint space)."""

from __future__ import annotations

import abc
from collections.abc import Sequence
import copy

import numpy as np

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.names import ODOM_FRAME
from rover_wbc.trajectories.spline import HermiteSpline

DEFAULT_LIMIT_DT = 0.01
"""Default sampling step [s] of :meth:`Trajectory.check_limits`."""


def check_frame(frame_id: str, allowed_frames: Sequence[str]) -> str:
    """Return ``frame_id`` if it is one of ``allowed_frames``.

    Raises:
        TrajectoryError: If it is not a non-empty string among the allowed frames.
    """
    if not isinstance(frame_id, str) or not frame_id:
        raise TrajectoryError(f'frame_id: expected a non-empty string, got {frame_id!r}')
    allowed = tuple(allowed_frames)
    if frame_id not in allowed:
        raise TrajectoryError(f'frame_id {frame_id!r} is not one of the allowed frames {allowed}')
    return frame_id


def check_limit_value(name: str, value) -> float | None:
    """Return a limit as a positive float, or None when it is None.

    Raises:
        TrajectoryError: If the limit is not a positive finite number.
    """
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise TrajectoryError(f'{name}: expected a positive number, got {value!r}') from exc
    if not np.isfinite(v) or v <= 0.0:
        raise TrajectoryError(f'{name}: expected a positive finite number, got {value!r}')
    return v


def raise_if_exceeds(quantity: str, values: np.ndarray, ts: np.ndarray, limit, name, unit):
    """Raise TrajectoryError at the first sample where ``values`` exceed ``limit``.

    The comparison allows a relative tolerance of 1e-9 so that a trajectory
    timed exactly at a limit (e.g. by :func:`minimum_duration`) passes.
    """
    if limit is None:
        return
    over = np.flatnonzero(values > limit * (1.0 + 1e-9))
    if over.size:
        k = int(over[0])
        worst = int(np.argmax(values))
        raise TrajectoryError(
            f'{quantity} {values[k]:.4g} {unit} at t={ts[k]:.4f} s exceeds {name}={limit:g} '
            f'{unit} (peak {values[worst]:.4g} {unit} at t={ts[worst]:.4f} s)'
        )


class Trajectory(abc.ABC):
    """A reference over ``[start_time, end_time]`` with two continuous derivatives.

    Before ``start_time`` it holds the start with zero velocity; from
    ``end_time`` on it holds the end with exactly zero velocity and reports
    ``stopped``. Subclasses keep their knot data in one
    :class:`~rover_wbc.trajectories.spline.HermiteSpline`.

    Attributes:
        frame_id: Frame the positions are expressed in (odom by default).
        hold_final: Whether the controller should regulate the final value once
            the trajectory stops (Section III.C) rather than merely hold.
    """

    _spline: HermiteSpline
    frame_id: str = ODOM_FRAME
    hold_final: bool = True

    @property
    def start_time(self) -> float:
        """Time of the first waypoint [s]."""
        return self._spline.start_time

    @property
    def end_time(self) -> float:
        """Time of the last waypoint [s]; the reference is stopped from then on."""
        return self._spline.end_time

    @property
    def duration(self) -> float:
        """``end_time - start_time`` [s]."""
        return self.end_time - self.start_time

    @property
    def times(self) -> np.ndarray:
        """Waypoint (knot) times (N,) [s], read-only."""
        return self._spline.times

    @abc.abstractmethod
    def sample(self, t: float):
        """Return the reference at time ``t`` [s]."""

    @abc.abstractmethod
    def starting_from(self, reference, min_segment: float = 0.0):
        """Return a trajectory that begins at ``reference`` (its time, value and rates)."""

    @abc.abstractmethod
    def check_limits(self, v_max: float, omega_max: float, a_max: float | None = None, **kw):
        """Raise TrajectoryError if the trajectory exceeds the given limits."""

    def shifted(self, t0: float):
        """Return a copy re-timed so that it starts at ``t0`` [s] (same shape and speeds).

        Raises:
            TrajectoryError: If ``t0`` is not finite.
        """
        t0 = float(t0)
        if not np.isfinite(t0):
            raise TrajectoryError(f'shifted: start time {t0} is not finite')
        out = copy.copy(self)
        s = self._spline
        out._spline = HermiteSpline(
            s.times + (t0 - s.start_time), s.values, s.velocities, s.accelerations
        )
        return out

    def _limit_times(self, dt: float | None) -> np.ndarray:
        """Sample times for limit checks: a uniform grid of step ``dt`` plus the knots."""
        dt = DEFAULT_LIMIT_DT if dt is None else check_limit_value('dt', dt)
        n = int(np.ceil(self.duration / dt)) + 1
        grid = np.linspace(self.start_time, self.end_time, max(n, 2))
        return np.union1d(grid, self.times)

    def _split_knots(self, reference_t: float, min_segment: float) -> np.ndarray:
        """Return the indices of the knots after ``reference_t + min_segment``.

        Raises:
            TrajectoryError: If no knot is left.
        """
        if not np.isfinite(reference_t):
            raise TrajectoryError('starting_from: reference time is not finite')
        min_segment = float(min_segment)
        if not np.isfinite(min_segment) or min_segment < 0.0:
            raise TrajectoryError(f'starting_from: min_segment must be >= 0, got {min_segment}')
        keep = np.flatnonzero(self.times > reference_t + min_segment)
        if keep.size == 0:
            raise TrajectoryError(
                f'starting_from: the trajectory ends at t={self.end_time:.4f} s, not after the '
                f'reference time {reference_t:.4f} s (+ min_segment {min_segment:g} s); '
                'shift it first (shifted(t0))'
            )
        return keep
