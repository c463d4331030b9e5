"""PNG figures in the manner of the paper's Figs. 7-21 (matplotlib, Agg backend).

Each function takes recorded runs (:class:`~rover_wbc.experiments.run_log.RunLog`)
and writes one PNG, returning its path. Reference curves are dashed, measured
ones solid; ground truth and odometry are both shown where they differ.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rover_wbc.exceptions import ConfigError  # noqa: E402
from rover_wbc.experiments.evaluation import (  # noqa: E402
    platform_errors,
    task_errors,
)
from rover_wbc.experiments.paper_results import paper_values  # noqa: E402
from rover_wbc.experiments.run_log import RunLog  # noqa: E402

_RAD2DEG = 180.0 / np.pi
_COLORS = ('tab:blue', 'tab:green', 'tab:red')


def _save(fig, path: Path) -> Path:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise ConfigError(f'{path}: cannot write plot: {exc}') from exc
    finally:
        plt.close(fig)
    return path


def _mark_stop(ax, log: RunLog) -> None:
    t_end = float(log.meta['trajectory_end_s'])
    if t_end <= log.t[-1]:
        ax.axvline(t_end, color='k', lw=0.8, ls=':', label='_t_end')


def _mark_pushes(ax, pushes) -> None:
    for p in pushes:
        ax.axvspan(p.t_start, p.t_end, color='orange' if p.target == 'ee' else 'violet',
                   alpha=0.15, lw=0)
        if p.label:
            ax.text(p.t_start, 1.0, f'({p.label})', transform=ax.get_xaxis_transform(),
                    va='top', fontsize=8)


def platform_path(log: RunLog, path) -> Path:
    """Fig. 7: desired and measured platform path in the (x, y) plane."""
    q_des = log['q_des']
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(q_des[:, 0], q_des[:, 1], 'k--', label='desired')
    ax.plot(log['xi_true'][:, 0], log['xi_true'][:, 1], color='tab:blue',
            label='measured (ground truth)')
    ax.plot(log['q'][:, 0], log['q'][:, 1], color='tab:orange', lw=0.8,
            label='odometry (controller)')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_aspect('equal', adjustable='datalim')
    ax.legend(fontsize=8)
    ax.set_title('Exp. 1: platform path (cf. Fig. 7)')
    return _save(fig, Path(path))


def platform_tracking(log: RunLog, path) -> Path:
    """Fig. 9: desired and measured (x, y, θ) over time; errors below."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    names = ('x [m]', 'y [m]', 'θ [rad]')
    for i in range(3):
        a1.plot(log.t, log['q_des'][:, i], '--', color=_COLORS[i], lw=1.0)
        a1.plot(log.t, log['xi_true'][:, i], color=_COLORS[i], label=names[i])
    a1.set_ylabel('position')
    a1.legend(fontsize=8, ncol=3)
    a1.set_title('Exp. 1: reference (dashed) and ground truth (solid) (cf. Fig. 9)')
    e_true = platform_errors(log, 'truth')
    e_odom = platform_errors(log, 'odom')
    for i, lab in enumerate(('x̃ [m]', 'ỹ [m]')):
        a2.plot(log.t, e_true.trans[:, i], color=_COLORS[i], label=lab)
        a2.plot(log.t, e_odom.trans[:, i], color=_COLORS[i], lw=0.6, alpha=0.5)
    a2.plot(log.t, e_true.rot[:, 2], color=_COLORS[2], label='θ̃ [rad]')
    a2.plot(log.t, e_odom.rot[:, 2], color=_COLORS[2], lw=0.6, alpha=0.5)
    a2.set_xlabel('t [s]')
    a2.set_ylabel('error (faint: odometry)')
    a2.legend(fontsize=8, ncol=3)
    _mark_stop(a2, log)
    return _save(fig, Path(path))


def task_error_comparison(logs: dict[str, RunLog], path) -> Path:
    """Fig. 12: translational and rotational end-effector errors per run (ground truth).

    Args:
        logs: ``{'torque': log, 'velocity': log, ...}``, one column per run.
        path: Output PNG.
    """
    fig, axes = plt.subplots(2, len(logs), figsize=(5 * len(logs), 5.5), sharex=True,
                             squeeze=False)
    for j, (name, log) in enumerate(logs.items()):
        e = task_errors(log, 'truth')
        for i, a in enumerate('xyz'):
            axes[0, j].plot(e.t, e.trans[:, i], color=_COLORS[i], label=f'{a}̃')
            axes[1, j].plot(e.t, e.rot[:, i] * _RAD2DEG, color=_COLORS[i], label=f'r{a}̃')
        axes[0, j].set_title(f'{name}')
        axes[0, j].set_ylabel('translational error [m]')
        axes[1, j].set_ylabel('rotational error [deg]')
        axes[1, j].set_xlabel('t [s]')
        for a in axes[:, j]:
            _mark_stop(a, log)
            a.legend(fontsize=7, ncol=3)
    fig.suptitle('Exp. 2: end-effector errors, ground truth (cf. Fig. 12)')
    return _save(fig, Path(path))


def rmse_bars(experiment: str, results: dict[str, dict], path,
              results_odom: dict[str, dict] | None = None) -> Path:
    """Fig. 13: bar chart of translational (cm) and rotational (deg) RMSE, sim beside paper.

    Args:
        experiment: Paper experiment whose numbers are drawn for comparison.
        results: ``{run name: metrics dict}`` from ground truth; a run name that
            starts with a platform mode ('torque...', 'velocity...') is matched
            to the paper's figure of that mode (none for '...observer' runs).
        path: Output PNG.
        results_odom: The same runs' odometry-based metrics (drawn if given).
    """
    names = list(results)
    series = [('this simulation (ground truth)', results)]
    if results_odom is not None:
        series.append(('this simulation (odometry)', results_odom))
    width = 0.8 / (len(series) + 1)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    for ax, key, scale, unit in ((axes[0], 'rmse_trans_m', 100.0, 'cm'),
                                 (axes[1], 'rmse_rot_rad', _RAD2DEG, 'deg')):
        x = np.arange(len(names))
        for j, (label, res) in enumerate(series):
            ax.bar(x + (j - len(series) / 2) * width, [res[n][key] * scale for n in names],
                   width, label=label)
        paper = []
        for n in names:
            mode = 'torque' if n.startswith('torque') else 'velocity'
            pv = paper_values(experiment, mode).get(key)
            paper.append(np.nan if pv is None or n.endswith('observer') else pv.value * scale)
        ax.bar(x + (len(series) / 2) * width, paper, width, label='paper (real rover, odometry)')
        ax.set_xticks(x, names, fontsize=8)
        ax.set_ylabel(f'RMSE [{unit}]')
        ax.legend(fontsize=7)
    fig.suptitle('End-effector RMSE (cf. Fig. 13)')
    return _save(fig, Path(path))


def kinematic_parameters(logs: dict[str, RunLog], path, pushes=(), title='') -> Path:
    """Figs. 14 and 21: v_ref vs v, β_ref vs β, κ_ref vs κ over time."""
    fig, axes = plt.subplots(3, len(logs), figsize=(5 * len(logs), 7), sharex=True,
                             squeeze=False)
    rows = (('v_ref', 'v', 'v [m/s]'), ('beta_ref', 'beta', 'β [rad]'),
            ('kappa_ref', 'kappa', 'κ [1/m]'))
    for j, (name, log) in enumerate(logs.items()):
        for i, (ref, meas, lab) in enumerate(rows):
            ax = axes[i, j]
            ax.plot(log.t, log[ref], 'k--', lw=1.0, label='reference')
            ax.plot(log.t, log[meas], color=_COLORS[i], lw=1.0, label='measured')
            ax.set_ylabel(lab)
            _mark_stop(ax, log)
            _mark_pushes(ax, pushes)
        axes[0, j].set_title(name)
        axes[0, j].legend(fontsize=7)
        axes[-1, j].set_xlabel('t [s]')
    fig.suptitle(title or 'Kinematic parameters: reference and measured')
    return _save(fig, Path(path))


def arm_joints(logs: dict[str, RunLog], null_space_ref: dict | None, path) -> Path:
    """Fig. 15: arm torques (joints 1-3), angles (1-3), and joints 4-6 with their targets."""
    fig, axes = plt.subplots(3, len(logs), figsize=(5 * len(logs), 7), sharex=True,
                             squeeze=False)
    for j, (name, log) in enumerate(logs.items()):
        for i in range(3):
            axes[0, j].plot(log.t, log['arm_torques'][:, i], color=_COLORS[i],
                            label=f'τ{i + 1}')
            axes[1, j].plot(log.t, log['q'][:, 3 + i], color=_COLORS[i], label=f'η{i + 1}')
            axes[2, j].plot(log.t, log['q'][:, 6 + i], color=_COLORS[i], label=f'η{i + 4}')
            if null_space_ref is not None and name in null_space_ref:
                axes[2, j].plot(log.t, null_space_ref[name][:, i], '--', color=_COLORS[i],
                                lw=0.8)
        axes[0, j].set_title(name)
        axes[0, j].set_ylabel('torque [Nm]')
        axes[1, j].set_ylabel('joints 1-3 [rad]')
        axes[2, j].set_ylabel('joints 4-6 [rad]')
        axes[2, j].set_xlabel('t [s]')
        for a in axes[:, j]:
            a.legend(fontsize=7, ncol=3)
            _mark_stop(a, log)
    fig.suptitle('Arm: commanded torques and joint angles (cf. Fig. 15)')
    return _save(fig, Path(path))


def stop_convergence(log: RunLog, path, before: float = 2.0, after: float = 4.0) -> Path:
    """Fig. 16: error norms from ``before`` s before to ``after`` s after the stop."""
    t_end = float(log.meta['trajectory_end_s'])
    m = log.between(t_end - before, t_end + after)
    e = task_errors(log, 'truth')
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(e.t[m] - t_end, e.trans_norm[m], color='tab:blue', label='‖x̃_trans‖ [m]')
    ax2 = ax.twinx()
    ax2.plot(e.t[m] - t_end, e.rot_norm[m], color='tab:green', label='‖x̃_rot‖ [rad]')
    ax.axvline(0.0, color='k', ls=':', lw=0.8)
    ax.set_xlabel('t − t_end [s]')
    ax.set_ylabel('translational [m]', color='tab:blue')
    ax2.set_ylabel('rotational [rad]', color='tab:green')
    ax.set_title(f'{log.meta.get("label", "")}: errors around the stop (cf. Fig. 16)')
    return _save(fig, Path(path))


def energy(log: RunLog, path, before: float = 2.0, after: float = 4.0) -> Path:
    """Fig. 17: storage function V and its parts around the stop."""
    t_end = float(log.meta['trajectory_end_s'])
    m = log.between(t_end - before, t_end + after)
    t = log.t[m] - t_end
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(t, log['V'][m], color='m', label='V')
    ax.plot(t, log['V_kin'][m], 'g-.', label='V_kin')
    ax.plot(t, log['V_pot'][m], 'b--', label='V_pot')
    ax.plot(t, log['V_ns'][m], color='gold', ls='-.', label='V_ns')
    ax.axvline(0.0, color='k', ls=':', lw=0.8)
    ax.set_xlabel('t − t_end [s]')
    ax.set_ylabel('energy [J]')
    ax.legend(fontsize=8)
    ax.set_title(f'{log.meta.get("label", "")}: energy function at the stop (cf. Fig. 17)')
    return _save(fig, Path(path))


def error_norms(log: RunLog, path, pushes=(), title='') -> Path:
    """Fig. 20: norms of the translational and rotational end-effector errors."""
    e = task_errors(log, 'truth')
    o = task_errors(log, 'odom')
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    a1.plot(e.t, e.trans_norm, color='tab:blue', label='ground truth')
    a1.plot(o.t, o.trans_norm, color='tab:blue', lw=0.7, alpha=0.5, label='odometry')
    a1.set_ylabel('‖x̃_trans‖ [m]')
    a1.legend(fontsize=7)
    a2.plot(e.t, e.rot_norm, color='tab:green', label='ground truth')
    a2.plot(o.t, o.rot_norm, color='tab:green', lw=0.7, alpha=0.5, label='odometry')
    a2.set_ylabel('‖x̃_rot‖ [rad]')
    a2.set_xlabel('t [s]')
    for a in (a1, a2):
        _mark_pushes(a, pushes)
        _mark_stop(a, log)
    a1.set_title(title or 'End-effector error norms (cf. Fig. 20)')
    return _save(fig, Path(path))


def positions(log: RunLog, path, pushes=(), title='') -> Path:
    """Fig. 19: platform and end-effector positions over time (ground truth)."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for i, a in enumerate('xy'):
        a1.plot(log.t, log['xi_true'][:, i], color=_COLORS[i], label=f'platform {a}')
    p_ee = log['T_world_ee_true'][:, :3, 3]
    p_des = log['T_odom_ee_des'][:, :3, 3]
    for i, a in enumerate('xyz'):
        a2.plot(log.t, p_ee[:, i], color=_COLORS[i], label=f'end effector {a}')
        a2.plot(log.t, p_des[:, i], '--', color=_COLORS[i], lw=0.8)
    a1.set_ylabel('platform [m]')
    a2.set_ylabel('end effector [m]')
    a2.set_xlabel('t [s]')
    for a in (a1, a2):
        a.legend(fontsize=7, ncol=3)
        _mark_pushes(a, pushes)
    a1.set_title(title or 'Positions of platform and end effector (cf. Fig. 19)')
    return _save(fig, Path(path))


def paths_3d(logs: dict[str, RunLog], path) -> Path:
    """Fig. 11: 3-D paths of platform and end effector."""
    fig = plt.figure(figsize=(7, 5))
    ax = fig.add_subplot(projection='3d')
    for j, (name, log) in enumerate(logs.items()):
        c = _COLORS[j % 3]
        p_ee = log['T_world_ee_true'][:, :3, 3]
        ax.plot(p_ee[:, 0], p_ee[:, 1], p_ee[:, 2], color=c, label=f'{name}: end effector')
        xi = log['xi_true']
        ax.plot(xi[:, 0], xi[:, 1], np.zeros(len(xi)), color=c, ls=':',
                label=f'{name}: platform')
    log0 = next(iter(logs.values()))
    p_des = log0['T_odom_ee_des'][:, :3, 3]
    ax.plot(p_des[:, 0], p_des[:, 1], p_des[:, 2], 'k--', lw=0.8, label='desired')
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_zlabel('z [m]')
    ax.legend(fontsize=7)
    ax.set_title('Platform and end-effector paths (cf. Fig. 11)')
    return _save(fig, Path(path))


