"""Plain-text table of a run's metrics beside the paper's reported numbers."""

from __future__ import annotations

import math

from rover_wbc.experiments.paper_results import PAPER_CONDITIONS, paper_values

_DISPLAY = {
    '_m': ('cm', 100.0),
    '_rad': ('deg', 180.0 / math.pi),
}

_ORDER = (
    'rmse_x_m', 'rmse_y_m', 'rmse_z_m', 'rmse_theta_rad',
    'max_x_m', 'max_y_m', 'max_z_m', 'max_theta_rad',
    'rmse_trans_m', 'rmse_rot_rad', 'max_trans_m', 'max_rot_rad',
    'final_trans_m', 'final_rot_rad',
)


def display_value(key: str, value: float | None) -> str:
    """Format a metric in cm or degrees according to its key's unit suffix."""
    if value is None or not math.isfinite(value):
        return '-'
    for suffix, (unit, scale) in _DISPLAY.items():
        if key.endswith(suffix):
            return f'{value * scale:.2f} {unit}'
    return f'{value:.4g}'


def comparison_table(
    experiment: str,
    platform_mode: str,
    terrain: str,
    metrics_truth: dict,
    metrics_odom: dict | None = None,
    keys: tuple[str, ...] | None = None,
) -> str:
    """Return a table: metric | sim (ground truth) | sim (odometry) | paper.

    Args:
        experiment: 'exp1', 'exp2' or 'exp3'.
        platform_mode: Platform mode of the simulated run.
        terrain: Terrain preset of the simulated run.
        metrics_truth: Metrics from the simulator's ground-truth poses.
        metrics_odom: Metrics from the odometry-based poses the controller sees.
        keys: Metric keys to show (default: those present, in a fixed order).
    """
    paper = paper_values(experiment, platform_mode)
    if keys is None:
        keys = tuple(k for k in _ORDER if k in metrics_truth)
    head = (f'{"metric":<16} {"sim truth":>12} {"sim odom":>12} {"paper":>16}')
    lines = [
        f'{experiment}: this simulation (MuJoCo, terrain={terrain}, platform={platform_mode}) '
        'beside the paper',
        f'  {PAPER_CONDITIONS[experiment]}',
        '  sim truth: simulator ground truth; sim odom: the odometry-based pose the controller '
        'sees',
        '  (the paper measured with wheel odometry, so its column compares with sim odom)',
        head,
        '-' * len(head),
    ]
    for k in keys:
        pv = paper.get(k)
        paper_txt = '-' if pv is None else f'{pv.quoted} ({pv.platform_mode})'
        odom = None if metrics_odom is None else metrics_odom.get(k)
        lines.append(
            f'{k:<16} {display_value(k, metrics_truth.get(k)):>12} '
            f'{display_value(k, odom):>12} {paper_txt:>16}'
        )
    return '\n'.join(lines)
