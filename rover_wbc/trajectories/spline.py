"""Piecewise quintic Hermite splines: the one interpolant behind every trajectory.

A :class:`HermiteSpline` is defined by *knot data*: at each knot time ``t_k``
the value, first and second derivative of a vector-valued curve. Between two
knots it is the unique quintic polynomial matching the six boundary values, so
the curve is C² by construction (value, velocity and acceleration are shared by
the two segments meeting at a knot).

Cubic splines (natural, or clamped to given end velocities) are represented
the same way: :meth:`HermiteSpline.cubic` solves the usual C² cubic spline and
stores its knot values and derivatives; a quintic Hermite segment with the
knot data of a cubic *is* that cubic (uniqueness of Hermite interpolation), so
nothing is approximated.

Coefficients are precomputed; evaluating one sample costs a bisection and one
(3, 6) x (6, dim) product.
"""

from __future__ import annotations

import bisect

import numpy as np
from scipy.interpolate import CubicSpline

from rover_wbc.exceptions import TrajectoryError

_D1 = np.arange(1.0, 6.0)  # d/dtau of tau^j, j = 1..5
_D2 = np.array((2.0, 6.0, 12.0, 20.0))  # d2/dtau2 of tau^j, j = 2..5


def check_times(name: str, times) -> np.ndarray:
    """Return ``times`` as a float array (N,), N >= 2, finite and strictly increasing.

    Raises:
        TrajectoryError: Naming the first offending index.
    """
    t = np.asarray(times, dtype=float)
    if t.ndim != 1:
        raise TrajectoryError(f'{name}: expected a 1-D sequence of times, got shape {t.shape}')
    if t.shape[0] < 2:
        raise TrajectoryError(f'{name}: need at least 2 waypoints, got {t.shape[0]}')
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise TrajectoryError(f'{name}: time {t[bad[0]]} at waypoint {bad[0]} is not finite')
    steps = np.diff(t)
    bad = np.flatnonzero(steps <= 0.0)
    if bad.size:
        k = int(bad[0])
        raise TrajectoryError(
            f'{name}: times must be strictly increasing, but waypoint {k + 1} '
            f'(t={t[k + 1]:.9g} s) does not come after waypoint {k} (t={t[k]:.9g} s)'
        )
    return t


def check_knot_array(name: str, a, n: int, dim: int) -> np.ndarray:
    """Return ``a`` as a finite float array (n, dim).

    Raises:
        TrajectoryError: On a bad shape or non-finite entries (naming the waypoint).
    """
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TrajectoryError(f'{name}: not a numeric array ({exc})') from exc
    if arr.shape != (n, dim):
        raise TrajectoryError(f'{name}: expected shape ({n}, {dim}), got {arr.shape}')
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        k, j = (int(v) for v in bad[0])
        raise TrajectoryError(f'{name}: entry {j} at waypoint {k} is not finite ({arr[k, j]})')
    return arr


def interior_accelerations(times: np.ndarray, velocities: np.ndarray) -> np.ndarray:
    """Estimate knot accelerations (N, dim) from knot velocities (N, dim).

    Interior knots get the slope of the piecewise-linear velocity profile
    (the weighted central difference exact for quadratics); the two end knots
    get zero, so a trajectory that starts and ends at rest also starts and
    ends with zero acceleration.
    """
    acc = np.zeros_like(velocities)
    if len(times) > 2:
        h0 = np.diff(times)[:-1, None]
        h1 = np.diff(times)[1:, None]
        s0 = (velocities[1:-1] - velocities[:-2]) / h0
        s1 = (velocities[2:] - velocities[1:-1]) / h1
        acc[1:-1] = (s0 * h1 + s1 * h0) / (h0 + h1)
    return acc


class HermiteSpline:
    """C² piecewise quintic spline through given knot values and derivatives.

    Attributes:
        times: Knot times (N,) [s], strictly increasing, read-only.
        values: Knot values (N, dim), read-only.
        velocities: Knot first derivatives (N, dim), read-only.
        accelerations: Knot second derivatives (N, dim), read-only.
    """

    def __init__(self, times, values, velocities, accelerations) -> None:
        """Build the spline from knot data.

        Args:
            times: Knot times (N,) [s], N >= 2, strictly increasing.
            values: Knot values (N, dim).
            velocities: First derivatives at the knots (N, dim) [unit/s].
            accelerations: Second derivatives at the knots (N, dim) [unit/s^2].

        Raises:
            TrajectoryError: On bad shapes, non-finite entries or bad times.
        """
        t = check_times('times', times)
        values = np.asarray(values, dtype=float)
        if values.ndim != 2:
            raise TrajectoryError(f'values: expected shape (N, dim), got {values.shape}')
        n, dim = t.shape[0], values.shape[1]
        p = check_knot_array('values', values, n, dim)
        v = check_knot_array('velocities', velocities, n, dim)
        a = check_knot_array('accelerations', accelerations, n, dim)
        for arr in (t, p, v, a):
            arr.flags.writeable = False
        self.times, self.values, self.velocities, self.accelerations = t, p, v, a
        self.dim = dim
        h = np.diff(t)[:, None]
        p0, p1, v0, v1, a0, a1 = p[:-1], p[1:], v[:-1], v[1:], a[:-1], a[1:]
        dp = p1 - p0
        c = np.empty((n - 1, 6, dim))
        c[:, 0] = p0
        c[:, 1] = v0
        c[:, 2] = 0.5 * a0
        c[:, 3] = (20.0 * dp - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h**2) / (2.0 * h**3)
        c[:, 4] = (-30.0 * dp + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h**2) / (
            2.0 * h**4
        )
        c[:, 5] = (12.0 * dp - 6.0 * (v1 + v0) * h + (a1 - a0) * h**2) / (2.0 * h**5)
        self._c = c
        self._c1 = c[:, 1:] * _D1[None, :, None]
        self._c2 = c[:, 2:] * _D2[None, :, None]
        self._t_list = [float(x) for x in t]
        self._n_seg = n - 1

    @classmethod
    def cubic(
        cls,
        times,
        values,
        boundary: str = 'clamped',
        start_velocity=None,
        end_velocity=None,
    ) -> HermiteSpline:
        """Return the C² cubic spline through ``values`` as a :class:`HermiteSpline`.

        Args:
            times: Knot times (N,) [s].
            values: Knot values (N, dim).
            boundary: ``'clamped'`` (first derivative fixed at both ends, zero
                unless given) or ``'natural'`` (zero second derivative at the ends).
            start_velocity: Clamped first derivative at the first knot (dim,).
            end_velocity: Clamped first derivative at the last knot (dim,).

        Raises:
            TrajectoryError: On bad input or an unknown boundary condition.
        """
        t = check_times('times', times)
        values = np.asarray(values, dtype=float)
        if values.ndim != 2:
            raise TrajectoryError(f'values: expected shape (N, dim), got {values.shape}')
        p = check_knot_array('values', values, t.shape[0], values.shape[1])
        dim = p.shape[1]
        if boundary == 'natural':
            if start_velocity is not None or end_velocity is not None:
                raise TrajectoryError(
                    "boundary 'natural' does not take start/end velocities; use 'clamped'"
                )
            bc = 'natural'
        elif boundary == 'clamped':
            v0 = np.zeros(dim) if start_velocity is None else start_velocity
            v1 = np.zeros(dim) if end_velocity is None else end_velocity
            v0 = check_knot_array('start_velocity', np.reshape(v0, (1, -1)), 1, dim)[0]
            v1 = check_knot_array('end_velocity', np.reshape(v1, (1, -1)), 1, dim)[0]
            bc = ((1, v0), (1, v1))
        else:
            raise TrajectoryError(f"boundary: expected 'clamped' or 'natural', got {boundary!r}")
        cs = CubicSpline(t, p, axis=0, bc_type=bc)
        return cls(t, p, cs(t, 1), cs(t, 2))

    @property
    def start_time(self) -> float:
        """First knot time [s]."""
        return self._t_list[0]

    @property
    def end_time(self) -> float:
        """Last knot time [s]."""
        return self._t_list[-1]

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return value, first and second derivative (each (dim,)) at time ``t`` [s].

        ``t`` outside the knot range is clamped to it (the polynomial is not
        extrapolated).
        """
        tl = self._t_list
        if t <= tl[0]:
            k, tau = 0, 0.0
        elif t >= tl[-1]:
            k = self._n_seg - 1
            tau = tl[-1] - tl[k]
        else:
            k = bisect.bisect_right(tl, t) - 1
            tau = t - tl[k]
        t2 = tau * tau
        t3 = t2 * tau
        t4 = t2 * t2
        basis = np.array(
            (
                (1.0, tau, t2, t3, t4, t4 * tau),
                (0.0, 1.0, 2.0 * tau, 3.0 * t2, 4.0 * t3, 5.0 * t4),
                (0.0, 0.0, 2.0, 6.0 * tau, 12.0 * t2, 20.0 * t3),
            )
        )
        out = basis @ self._c[k]
        return out[0], out[1], out[2]

    def evaluate_many(self, ts) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`evaluate`: arrays (M, dim) for the times ``ts`` (M,)."""
        ts = np.clip(np.asarray(ts, dtype=float), self.times[0], self.times[-1])
        k = np.clip(np.searchsorted(self.times, ts, side='right') - 1, 0, self._n_seg - 1)
        tau = ts - self.times[k]
        pw = tau[:, None] ** np.arange(6.0)[None, :]
        val = np.einsum('mj,mjd->md', pw, self._c[k])
        vel = np.einsum('mj,mjd->md', pw[:, :5], self._c1[k])
        acc = np.einsum('mj,mjd->md', pw[:, :4], self._c2[k])
        return val, vel, acc
