"""Error series and metrics of a recorded run, from ground truth and from odometry.

The controller only sees wheel odometry (as the LRU2 in the paper); the
simulator also knows where the rover really is. Both error series are
computed: ``truth`` (simulator pose against the reference: what the
experiments are scored on) and ``odom`` (the controller's own estimate
against the reference: what the paper could measure).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rover_wbc.experiments.metrics import (
    TrackingMetrics,
    platform_metrics,
    pose_errors,
    task_metrics,
    wrap_angle,
)
from rover_wbc.experiments.run_log import RunLog


@dataclasses.dataclass(frozen=True)
class ErrorSeries:
    """Error time series of one run.

    Attributes:
        t: Times (N,), s.
        trans: Translational errors (N, 3), m (platform: x, y, 0).
        rot: Rotational errors (N, 3), rad (platform: 0, 0, θ̃).
    """

    t: np.ndarray
    trans: np.ndarray
    rot: np.ndarray

    @property
    def trans_norm(self) -> np.ndarray:
        """‖translational error‖ (N,), m."""
        return np.linalg.norm(self.trans, axis=1)

    @property
    def rot_norm(self) -> np.ndarray:
        """‖rotational error‖ (N,), rad."""
        return np.linalg.norm(self.rot, axis=1)


def tracking_window(log: RunLog) -> tuple[float, float]:
    """Return the tracking window (trajectory start, trajectory end) of a run, s."""
    t_from = float(log.meta['trajectory_start_s'])
    t_to = min(float(log.meta['trajectory_end_s']), float(log.t[-1]))
    return t_from, max(t_to, t_from)


def has_joint_reference(log: RunLog) -> bool:
    """Return whether the run tracked a joint trajectory (its reference was recorded)."""
    return bool(np.isfinite(log['q_des'][-1]).all())


def task_errors(log: RunLog, source: str = 'truth') -> ErrorSeries:
    """Return the end-effector errors of a run.

    Args:
        log: A recorded run.
        source: 'truth' (simulator's end-effector pose) or 'odom' (the
            controller's, from odometry and joint encoders).
    """
    T_act = log['T_world_ee_true'] if source == 'truth' else log['T_odom_ee']
    p_err, r_err = pose_errors(log['T_odom_ee_des'], T_act)
    return ErrorSeries(t=log.t, trans=p_err, rot=r_err)


def platform_reference(log: RunLog) -> np.ndarray:
    """Return the platform reference (x, y, θ) (N, 3) of a joint-trajectory run.

    Samples before the trajectory starts (NaN) take the first reference
    sample (the controller holds that pose); without any reference, the
    measured start pose.
    """
    q_des = np.array(log['q_des'][:, :3])
    valid = np.isfinite(q_des).all(axis=1)
    if not valid.any():
        q_des[:] = log['q'][0, :3]
    else:
        q_des[~valid] = q_des[np.flatnonzero(valid)[0]]
    return q_des


def platform_errors(log: RunLog, source: str = 'truth') -> ErrorSeries:
    """Return the platform pose errors (x, y, θ) against a joint trajectory's reference.

    Samples before the trajectory starts (NaN reference) are compared with the
    first reference sample.
    """
    q_des = platform_reference(log)
    act = log['xi_true'] if source == 'truth' else log['q'][:, :3]
    err = act - q_des
    err[:, 2] = wrap_angle(err[:, 2])
    zeros = np.zeros(len(log.t))
    trans = np.column_stack([err[:, 0], err[:, 1], zeros])
    rot = np.column_stack([zeros, zeros, err[:, 2]])
    return ErrorSeries(t=log.t, trans=trans, rot=rot)


def evaluate_task(log: RunLog) -> dict[str, TrackingMetrics]:
    """Return ``{'truth': ..., 'odom': ...}`` end-effector metrics of a run."""
    t_from, t_to = tracking_window(log)
    out = {}
    for source in ('truth', 'odom'):
        e = task_errors(log, source)
        out[source] = task_metrics(e.t, e.trans, e.rot, t_from, t_to)
    return out


def evaluate_platform(log: RunLog) -> dict[str, TrackingMetrics]:
    """Return ``{'truth': ..., 'odom': ...}`` platform metrics (Table 2) of a run."""
    t_from, t_to = tracking_window(log)
    q_des = platform_reference(log)
    out = {}
    for source, act in (('truth', log['xi_true']), ('odom', log['q'][:, :3])):
        out[source] = platform_metrics(log.t, q_des, act, t_from, t_to)
    return out
