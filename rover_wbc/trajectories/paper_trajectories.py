"""The reference trajectories of the paper's three experiments (Section IV).

The paper shows its references only as plots (Fig. 7, 9, 10) and a few
numbers, so the exact curves are reconstructions; every choice is a keyword
argument with the value used here as its default and documented below and in
docs/trajectories.md.

- Exp. 1 (Fig. 7, 9): a sinusoidal platform path driven at a constant
  0.05 m/s along its x axis, θ along the path tangent; joint space.
- Exp. 2 (Fig. 10): periodic x/y motion of the end effector relative to its
  start with a 10 cm rise in z and a stop at ``t_end``; peak speed about
  0.14 m/s (Section IV.C.1); all other DOF constant.
- Exp. 3: a straight line of the end effector at -5 cm/s in x.

Each function takes the measured start (pose or q) and returns a trajectory
starting there at rest at ``t0``. Speeds ramp up and down with minimum-jerk
rate profiles over ``ramp_time`` so the reference is C² including its start
and stop (``ramp_time=0`` gives the paper's abrupt start/stop instead). The
analytic curves are sampled every ``knot_spacing`` seconds with their exact
first and second derivatives and joined by quintic Hermite segments; the
interpolation error is below 1e-8 m for the defaults.
"""

from __future__ import annotations

import math

import numpy as np

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.trajectories.joint_trajectory import JointTrajectory
from rover_wbc.trajectories.so3 import rotation_about_z
from rover_wbc.trajectories.task_trajectory import TaskTrajectory, check_poses


def _positive(name: str, value, allow_zero: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0.0 or (v == 0.0 and not allow_zero):
        raise TrajectoryError(f'{name}: expected a {"non-negative" if allow_zero else "positive"}'
                              f' finite number, got {value!r}')
    return v


def ramped_progress(t, length: float, speed: float, ramp_time: float):
    """Progress ``s(t)`` along a path of ``length`` at ``speed`` with smooth ramps.

    The rate ``s_dot`` rises from 0 to ``speed`` over ``ramp_time`` with the
    minimum-jerk profile ``10 u^3 - 15 u^4 + 6 u^5`` (``u = t / ramp_time``),
    stays constant, and falls symmetrically to 0 at ``T = length / speed +
    ramp_time``.

    Args:
        t: Times (M,) [s] from the start (clipped to [0, T]).
        length: Path length (same unit as ``s``), > 0.
        speed: Cruise rate of ``s`` [unit/s], > 0.
        ramp_time: Duration of each ramp [s], >= 0, with ``length >= speed * ramp_time``.

    Returns:
        ``(s, s_dot, s_ddot)`` arrays (M,) and the total duration ``T`` [s].

    Raises:
        TrajectoryError: If the path is too short for the two ramps.
    """
    length = _positive('length', length)
    speed = _positive('speed', speed)
    ramp_time = _positive('ramp_time', ramp_time, allow_zero=True)
    if length < speed * ramp_time:
        raise TrajectoryError(
            f'path of length {length:g} is too short for two ramps of {ramp_time:g} s at '
            f'{speed:g}/s (needs at least {speed * ramp_time:g})'
        )
    total = length / speed + ramp_time
    t = np.clip(np.asarray(t, dtype=float), 0.0, total)

    def up(tt):
        if ramp_time == 0.0:
            return np.zeros_like(tt), np.full_like(tt, speed), np.zeros_like(tt)
        u = np.clip(tt / ramp_time, 0.0, 1.0)
        u2 = u * u
        s = speed * ramp_time * u2 * u2 * (2.5 - 3.0 * u + u2)
        sd = speed * u2 * u * (10.0 - 15.0 * u + 6.0 * u2)
        sdd = speed / ramp_time * 30.0 * u2 * (1.0 - u) ** 2
        return s, sd, sdd

    s = speed * (t - 0.5 * ramp_time)
    sd = np.full_like(t, speed)
    sdd = np.zeros_like(t)
    first = t < ramp_time
    last = t > total - ramp_time
    s1, sd1, sdd1 = up(t[first])
    s[first], sd[first], sdd[first] = s1, sd1, sdd1
    s2, sd2, sdd2 = up(total - t[last])
    s[last], sd[last], sdd[last] = length - s2, sd2, -sdd2
    return s, sd, sdd, total


def _knot_times(total: float, ramp_time: float, knot_spacing: float) -> np.ndarray:
    """Knots every <= ``knot_spacing`` s, including the ramp boundaries."""
    knot_spacing = _positive('knot_spacing', knot_spacing)
    edges = sorted({0.0, min(ramp_time, total), max(total - ramp_time, 0.0), total})
    parts = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b > a:
            n = max(1, math.ceil((b - a) / knot_spacing - 1e-9))
            parts.append(np.linspace(a, b, n + 1)[:-1])
    parts.append(np.array((total,)))
    return np.concatenate(parts)


def _task_from_offsets(T_start, t0, ts, offsets, vel, acc, q_y_start, **kw) -> TaskTrajectory:
    """TaskTrajectory with constant orientation and position ``p_start + offsets``."""
    T_start = check_poses('T_start', [T_start])[0]
    n = ts.shape[0]
    poses = np.repeat(T_start[None], n, axis=0)
    poses[:, :3, 3] += offsets
    twists = np.zeros((n, 6))
    accels = np.zeros((n, 6))
    twists[:, :3] = vel
    accels[:, :3] = acc
    extra = {}
    if q_y_start is not None:
        q = np.asarray(q_y_start, dtype=float)
        extra = {'q_y': np.repeat(q.reshape(1, -1), n, axis=0),
                 'q_y_dot': np.zeros((n, q.size)), 'q_y_ddot': np.zeros((n, q.size))}
    return TaskTrajectory(t0 + ts, poses, twists=twists, accels=accels, **extra, **kw)


def exp1_platform_sinusoid(
    q_start,
    *,
    speed: float = 0.05,
    amplitude: float = 0.125,
    wavelength: float = 2.0,
    distance: float = 4.0,
    ramp_time: float = 2.0,
    t0: float = 0.0,
    knot_spacing: float = 0.1,
    **kw,
) -> JointTrajectory:
    """Exp. 1: sinusoidal platform path at a constant 0.05 m/s along x (Fig. 7, 9).

    In the platform's start frame (x forward): ``x_l = s(t)``,
    ``y_l = amplitude (1 - cos(2 pi x_l / wavelength))``, heading
    ``θ_l = atan(dy_l/dx_l)`` (the path tangent). The ``1 - cos`` form (rather
    than ``sin``) makes the path start tangent to the platform's heading, so
    the reference starts at the measured pose with no heading jump; the
    defaults give 0.25 m peak-to-peak lateral motion over 2 m wavelengths and
    at most 21 deg heading change. ``s_dot = speed`` after a ``ramp_time`` ramp.
    The arm joints stay at ``q_start[3:]``.

    Args:
        q_start: Start configuration (9,) (x, y, θ in odom, then η).
        speed: Speed along the path's x axis [m/s].
        amplitude: Lateral amplitude [m].
        wavelength: Spatial period along x [m].
        distance: Distance travelled along x [m].
        ramp_time: Speed ramp duration at start and end [s].
        t0: Start time [s].
        knot_spacing: Sampling of the analytic path for interpolation [s].
        **kw: Passed to :class:`JointTrajectory` (frame_id, allowed_frames, hold_final).

    Raises:
        TrajectoryError: On invalid arguments.
    """
    q0 = np.asarray(q_start, dtype=float)
    if q0.shape != (9,) or not np.isfinite(q0).all():
        raise TrajectoryError(f'q_start: expected 9 finite numbers, got {q_start!r}')
    amplitude = _positive('amplitude', amplitude, allow_zero=True)
    k = 2.0 * math.pi / _positive('wavelength', wavelength)
    _, _, _, total = ramped_progress([0.0], distance, speed, ramp_time)
    ts = _knot_times(total, ramp_time, knot_spacing)
    s, sd, sdd, _ = ramped_progress(ts, distance, speed, ramp_time)
    f = amplitude * (1.0 - np.cos(k * s))
    f1 = amplitude * k * np.sin(k * s)
    f2 = amplitude * k * k * np.cos(k * s)
    f3 = -amplitude * k**3 * np.sin(k * s)
    g1 = f2 / (1.0 + f1**2)
    g2 = (f3 * (1.0 + f1**2) - 2.0 * f1 * f2**2) / (1.0 + f1**2) ** 2
    local = np.stack((s, f, np.arctan(f1)), axis=1)
    local_d = np.stack((sd, f1 * sd, g1 * sd), axis=1)
    local_dd = np.stack((sdd, f2 * sd**2 + f1 * sdd, g2 * sd**2 + g1 * sdd), axis=1)
    R = rotation_about_z(q0[2])[:2, :2]
    n = ts.shape[0]
    q = np.tile(q0, (n, 1))
    qd = np.zeros((n, 9))
    qdd = np.zeros((n, 9))
    q[:, :2] += local[:, :2] @ R.T
    q[:, 2] += local[:, 2]
    qd[:, :2] = local_d[:, :2] @ R.T
    qd[:, 2] = local_d[:, 2]
    qdd[:, :2] = local_dd[:, :2] @ R.T
    qdd[:, 2] = local_dd[:, 2]
    return JointTrajectory(t0 + ts, q, velocities=qd, accelerations=qdd, **kw)


def exp2_cartesian(
    T_start,
    *,
    q_y_start=None,
    period: float = 20.0,
    amplitude_x: float = 0.45,
    amplitude_y: float = 0.20,
    z_rise: float = 0.10,
    n_periods: float = 2.0,
    ramp_time: float = 3.0,
    yaw: float = 0.0,
    t0: float = 0.0,
    knot_spacing: float = 0.2,
    **kw,
) -> TaskTrajectory:
    """Exp. 2: periodic Cartesian end-effector motion ending in a stop (Fig. 10).

    Offsets from the start position, in odom axes rotated by ``yaw`` about z:
    ``dx = amplitude_x sin(phi)``, ``dy = amplitude_y (1 - cos(phi))``,
    ``dz = z_rise s / L`` with ``phi = 2 pi s / period`` and the phase time
    ``s(t)`` running at rate 1 after a ``ramp_time`` ramp, up to
    ``L = n_periods period``; then the reference stops (``t_end = t0 + L +
    ramp_time``) and all values stay constant. The orientation (and q_y) stay
    at their start values. Peak speed is
    ``2 pi amplitude_x / period`` = 0.141 m/s for the defaults, matching the
    "up to 0.14 m/s" of Section IV.C.1; with whole periods the end effector
    ends above its start, 10 cm higher.

    Args:
        T_start: Measured end-effector pose (4, 4) in odom.
        q_y_start: Optional null-space joint targets (k,) [rad], held constant.
        period: Period of the x/y motion [s].
        amplitude_x: Amplitude along x [m].
        amplitude_y: Amplitude along y [m] (y moves between 0 and 2 amplitude_y).
        z_rise: Total rise in z [m] (the "ramp" of Fig. 10).
        n_periods: Number of periods before the stop.
        ramp_time: Speed ramp at start and stop [s] (0: abrupt, as in the paper).
        yaw: Rotation of the pattern about odom z [rad].
        t0: Start time [s].
        knot_spacing: Sampling of the analytic curve for interpolation [s].
        **kw: Passed to :class:`TaskTrajectory` (null_space_joints, frame_id, ...).

    Raises:
        TrajectoryError: On invalid arguments.
    """
    period = _positive('period', period)
    length = period * _positive('n_periods', n_periods)
    _, _, _, total = ramped_progress([0.0], length, 1.0, ramp_time)
    ts = _knot_times(total, ramp_time, knot_spacing)
    s, sd, sdd, _ = ramped_progress(ts, length, 1.0, ramp_time)
    w = 2.0 * math.pi / period
    phi, phid, phidd = w * s, w * sd, w * sdd
    ax, ay, rz = float(amplitude_x), float(amplitude_y), float(z_rise) / length
    sp, cp = np.sin(phi), np.cos(phi)
    off = np.stack((ax * sp, ay * (1.0 - cp), rz * s), axis=1)
    vel = np.stack((ax * cp * phid, ay * sp * phid, rz * sd), axis=1)
    acc = np.stack((ax * (cp * phidd - sp * phid**2), ay * (sp * phidd + cp * phid**2),
                    rz * sdd), axis=1)
    Rz = rotation_about_z(float(yaw))
    return _task_from_offsets(T_start, float(t0), ts, off @ Rz.T, vel @ Rz.T, acc @ Rz.T,
                              q_y_start, **kw)


def exp3_line(
    T_start,
    *,
    q_y_start=None,
    velocity: float = -0.05,
    duration: float = 40.0,
    ramp_time: float = 2.0,
    direction=(1.0, 0.0, 0.0),
    t0: float = 0.0,
    knot_spacing: float = 0.25,
    **kw,
) -> TaskTrajectory:
    """Exp. 3: a straight line of the end effector at ``velocity`` along ``direction``.

    ``x_des_dot = -5 cm/s`` along odom x (Section IV.C.2) after a
    ``ramp_time`` ramp; the motion lasts ``duration`` seconds in total (ramps
    included; the paper's run lasts beyond 26 s, 40 s by default) and
    covers ``|velocity| (duration - ramp_time)`` metres. Orientation and q_y
    stay constant.

    Args:
        T_start: Measured end-effector pose (4, 4) in odom.
        q_y_start: Optional null-space joint targets (k,) [rad], held constant.
        velocity: Signed speed along ``direction`` [m/s].
        duration: Total duration [s].
        ramp_time: Speed ramp at start and end [s].
        direction: Direction (3,) in odom, normalised here.
        t0: Start time [s].
        knot_spacing: Sampling of the analytic curve for interpolation [s].
        **kw: Passed to :class:`TaskTrajectory`.

    Raises:
        TrajectoryError: On invalid arguments.
    """
    u = np.asarray(direction, dtype=float)
    if u.shape != (3,) or not np.isfinite(u).all() or np.linalg.norm(u) < 1e-9:
        raise TrajectoryError(f'direction: expected a non-zero 3-vector, got {direction!r}')
    u = u / np.linalg.norm(u)
    velocity = float(velocity)
    if not math.isfinite(velocity) or velocity == 0.0:
        raise TrajectoryError(f'velocity: expected a non-zero finite speed, got {velocity!r}')
    speed = abs(velocity)
    duration = _positive('duration', duration)
    ramp_time = _positive('ramp_time', ramp_time, allow_zero=True)
    if duration < 2.0 * ramp_time:
        raise TrajectoryError(f'duration {duration:g} s is shorter than two ramps of '
                              f'{ramp_time:g} s')
    length = speed * (duration - ramp_time)
    ts = _knot_times(duration, ramp_time, knot_spacing)
    s, sd, sdd, _ = ramped_progress(ts, length, speed, ramp_time)
    sign = math.copysign(1.0, velocity)
    return _task_from_offsets(T_start, float(t0), ts, sign * np.outer(s, u),
                              sign * np.outer(sd, u), sign * np.outer(sdd, u), q_y_start, **kw)
