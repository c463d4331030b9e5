"""Tracking-error metrics of an experiment run: RMSE, maximum and final errors.

Conventions (the same for every experiment, documented in docs/experiments.md):

- Translational error ``p_err = p - p_des`` (m), in the odom/world axes.
- Rotational error ``r_err = log(R R_des^T)`` (rad), the rotation vector that
  takes the desired to the actual orientation, in the odom/world axes; its norm
  is the geodesic angle. (The paper parameterizes rotational errors in YPR
  Euler angles; for the small errors seen here the two agree to first order.)
- ``rmse_trans_m = sqrt(mean(|p_err|^2))`` and ``rmse_rot_rad =
  sqrt(mean(|r_err|^2))`` over the tracking window (trajectory start to its
  stop), ``max_*`` the largest norm in that window, ``final_*`` the norm at
  the last sample of the run (after the stop and the regulation phase).
- Platform metrics (Exp. 1) use the platform pose error (x, y, θ) with θ
  wrapped to (-π, π]: ``rmse_x_m`` etc. per coordinate, ``rmse_trans_m`` and
  ``max_trans_m`` of the planar position error norm, ``*_rot_rad`` of |θ̃|.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from rover_wbc.exceptions import ConfigError, ShapeError, check_finite


def wrap_angle(a) -> np.ndarray:
    """Return angles ``a`` (any shape, rad) wrapped to (-π, π]."""
    a = np.asarray(a, dtype=float)
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def pose_errors(T_des, T_act) -> tuple[np.ndarray, np.ndarray]:
    """Return the translational and rotational errors of pose series.

    Args:
        T_des: Desired poses, shape (N, 4, 4), in one frame (odom/world).
        T_act: Actual poses, shape (N, 4, 4), in the same frame.

    Returns:
        ``(p_err, r_err)``, each shape (N, 3): ``p - p_des`` in m and the
        rotation vector of ``R R_des^T`` in rad (frame axes).

    Raises:
        ShapeError: If the arrays are not (N, 4, 4) of equal N.
        NonFiniteError: If they hold NaN or infinite entries.
    """
    T_des = check_finite('T_des', T_des)
    T_act = check_finite('T_act', T_act)
    if T_des.ndim != 3 or T_des.shape[1:] != (4, 4):
        raise ShapeError('T_des', (-1, 4, 4), T_des.shape)
    if T_act.shape != T_des.shape:
        raise ShapeError('T_act', T_des.shape, T_act.shape)
    p_err = T_act[:, :3, 3] - T_des[:, :3, 3]
    R_rel = np.einsum('nij,nkj->nik', T_act[:, :3, :3], T_des[:, :3, :3])
    r_err = Rotation.from_matrix(R_rel).as_rotvec()
    return p_err, r_err


def _window(t: np.ndarray, t_from: float, t_to: float) -> np.ndarray:
    mask = (t >= t_from) & (t <= t_to)
    if not mask.any():
        raise ConfigError(
            f'metrics window [{t_from:.3f}, {t_to:.3f}] s holds no sample '
            f'(run covers [{t[0]:.3f}, {t[-1]:.3f}] s)'
        )
    return mask


def _rms(a: np.ndarray) -> float:
    return float(math.sqrt(np.mean(np.square(a)))) if a.size else 0.0


@dataclasses.dataclass(frozen=True)
class TrackingMetrics:
    """Error figures of one run (m and rad).

    Attributes:
        rmse_trans_m: RMSE of the translational error norm over the tracking window.
        rmse_rot_rad: RMSE of the rotational error norm over the tracking window.
        max_trans_m: Largest translational error norm in the tracking window.
        max_rot_rad: Largest rotational error norm in the tracking window.
        final_trans_m: Translational error norm at the end of the run.
        final_rot_rad: Rotational error norm at the end of the run.
        rmse_axes: Per-axis RMSE, a dict such as ``{'rmse_x_m': ...}``.
        max_axes: Per-axis maximum absolute error, ``{'max_x_m': ...}``.
        window_s: The tracking window ``(t_from, t_to)`` in s.
    """

    rmse_trans_m: float
    rmse_rot_rad: float
    max_trans_m: float
    max_rot_rad: float
    final_trans_m: float
    final_rot_rad: float
    rmse_axes: dict
    max_axes: dict
    window_s: tuple

    def to_dict(self) -> dict:
        """Return the flat dict written into the JSON ``metrics`` object."""
        out = {
            'rmse_trans_m': self.rmse_trans_m,
            'rmse_rot_rad': self.rmse_rot_rad,
            'max_trans_m': self.max_trans_m,
            'max_rot_rad': self.max_rot_rad,
            'final_trans_m': self.final_trans_m,
            'final_rot_rad': self.final_rot_rad,
        }
        out.update(self.rmse_axes)
        out.update(self.max_axes)
        out['window_s'] = list(self.window_s)
        return out


def task_metrics(t, p_err, r_err, t_from: float, t_to: float) -> TrackingMetrics:
    """Return end-effector metrics from error series.

    Args:
        t: Sample times, shape (N,), s, increasing.
        p_err: Translational errors, shape (N, 3), m.
        r_err: Rotational errors (rotation vectors), shape (N, 3), rad.
        t_from: Start of the tracking window, s.
        t_to: End of the tracking window (the trajectory stop), s.

    Raises:
        ShapeError: On mismatching shapes.
        ConfigError: If the window holds no sample.
    """
    t, p_err, r_err = _check_series(t, p_err, r_err)
    mask = _window(t, t_from, t_to)
    e_p = np.linalg.norm(p_err, axis=1)
    e_r = np.linalg.norm(r_err, axis=1)
    rmse_axes = {f'rmse_{a}_m': _rms(p_err[mask, i]) for i, a in enumerate('xyz')}
    rmse_axes.update({f'rmse_r{a}_rad': _rms(r_err[mask, i]) for i, a in enumerate('xyz')})
    max_axes = {f'max_{a}_m': float(np.max(np.abs(p_err[mask, i]))) for i, a in enumerate('xyz')}
    return TrackingMetrics(
        rmse_trans_m=_rms(e_p[mask]),
        rmse_rot_rad=_rms(e_r[mask]),
        max_trans_m=float(np.max(e_p[mask])),
        max_rot_rad=float(np.max(e_r[mask])),
        final_trans_m=float(e_p[-1]),
        final_rot_rad=float(e_r[-1]),
        rmse_axes=rmse_axes,
        max_axes=max_axes,
        window_s=(float(t_from), float(t_to)),
    )


def platform_metrics(t, xi_des, xi_act, t_from: float, t_to: float) -> TrackingMetrics:
    """Return platform metrics (Exp. 1, Table 2) from pose series (x, y, θ).

    Args:
        t: Sample times, shape (N,), s.
        xi_des: Desired platform poses (x, y, θ), shape (N, 3), m and rad.
        xi_act: Actual platform poses, shape (N, 3), same frame.
        t_from: Start of the tracking window, s.
        t_to: End of the tracking window, s.

    Returns:
        Metrics with ``rmse_axes`` = ``rmse_x_m, rmse_y_m, rmse_theta_rad`` and
        ``max_axes`` = ``max_x_m, max_y_m, max_theta_rad``; the translational
        figures use the planar error norm, the rotational ones |θ̃|.
    """
    t, xi_des, xi_act = _check_series(t, xi_des, xi_act)
    err = xi_act - xi_des
    err[:, 2] = wrap_angle(err[:, 2])
    mask = _window(t, t_from, t_to)
    e_p = np.linalg.norm(err[:, :2], axis=1)
    e_r = np.abs(err[:, 2])
    names = ('x_m', 'y_m', 'theta_rad')
    return TrackingMetrics(
        rmse_trans_m=_rms(e_p[mask]),
        rmse_rot_rad=_rms(e_r[mask]),
        max_trans_m=float(np.max(e_p[mask])),
        max_rot_rad=float(np.max(e_r[mask])),
        final_trans_m=float(e_p[-1]),
        final_rot_rad=float(e_r[-1]),
        rmse_axes={f'rmse_{n}': _rms(err[mask, i]) for i, n in enumerate(names)},
        max_axes={f'max_{n}': float(np.max(np.abs(err[mask, i]))) for i, n in enumerate(names)},
        window_s=(float(t_from), float(t_to)),
    )


def _check_series(t, a, b) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = check_finite('t', t)
    a = np.array(check_finite('errors', a))
    b = np.array(check_finite('errors', b))
    if t.ndim != 1 or t.size == 0:
        raise ShapeError('t', (-1,), t.shape)
    for name, x in (('first series', a), ('second series', b)):
        if x.shape != (t.size, 3):
            raise ShapeError(name, (t.size, 3), x.shape)
    return t, a, b


def distribution(values) -> dict:
    """Return ``{'min', 'median', 'p90', 'max', 'n'}`` of a sequence of floats.

    Raises:
        ConfigError: If ``values`` is empty.
    """
    v = np.asarray(list(values), dtype=float)
    if v.size == 0:
        raise ConfigError('distribution: no values')
    return {
        'n': int(v.size),
        'min': float(np.min(v)),
        'median': float(np.median(v)),
        'p90': float(np.percentile(v, 90.0)),
        'max': float(np.max(v)),
    }


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.floating | float):
        return float(x) if math.isfinite(float(x)) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    if hasattr(x, 'value') and hasattr(x, 'name'):  # an Enum
        return x.value
    return x


def write_json(path, document: dict) -> Path:
    """Write ``document`` (dicts, lists, numbers, numpy values, enums) as JSON.

    Non-finite floats are written as ``null``. Parent folders are created.

    Raises:
        ConfigError: If the file cannot be written.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(_jsonable(document), indent=2) + '\n', encoding='utf-8')
    except OSError as exc:
        raise ConfigError(f'{path}: cannot write JSON: {exc}') from exc
    return path
