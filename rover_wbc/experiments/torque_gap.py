"""Beyond the paper: closing the torque-mode gap of Exp. 2 with a τ_wgc estimator.

The paper finds the end-effector error about 2.2 times larger with platform
torque control than with platform velocity control and blames the
uncompensated wheel-ground forces τ_wgc (Assumption 3, Sec. IV.C.1). The
controller offers a momentum-based disturbance observer on the platform
coordinate (controller parameter ``wgc.model: observer``, gain
``wgc.observer_gain``). This study runs, on the soil preset:

1. Exp. 2 in torque mode without estimator (the paper's setting),
2. Exp. 2 in torque mode with the observer,
3. Exp. 2 in velocity mode,

and reports the torque/velocity RMSE ratios (goal: at most
:data:`GOAL_RATIO`), then

4. Exp. 3 in torque mode without and with the observer, to check that the
   platform still yields to the pushes (an observer that estimates every
   force on the platform also "compensates" an operator's push; its
   bandwidth decides how much compliance is left).

Every number comes from the runs made here.
"""

from __future__ import annotations

from pathlib import Path
import sys

from rover_wbc.experiments import plots
from rover_wbc.experiments.comparison_table import display_value
from rover_wbc.experiments.experiment import RunOptions, RunResult
from rover_wbc.experiments.registry import get_experiment, run_parallel

GOAL_RATIO = 1.3
"""Goal of the study: torque-mode RMSE at most 1.3 times the velocity-mode RMSE."""
OBSERVER = {'wgc.model': 'observer'}
"""Controller parameters of the estimator variant."""
YIELD_PUSHES = ('d', 'e')
"""Exp. 3 pushes on the platform used to judge whether it still yields."""


def variants(base: RunOptions) -> dict[str, RunOptions]:
    """Return the Exp. 2 runs of the study by name."""
    return {
        'torque': base.replace(platform_mode='torque', label='torque'),
        'torque+observer': base.replace(platform_mode='torque', config_overrides=OBSERVER,
                                        label='torque+observer'),
        'velocity': base.replace(platform_mode='velocity', label='velocity'),
    }


def run_study(base: RunOptions, exp3_base: RunOptions | None = None,
              reuse: dict[str, RunResult] | None = None, jobs: int = 1) -> dict:
    """Run the study; return its document (and the results under ``'_results'``).

    Args:
        base: Options of the Exp. 2 runs (terrain 'soil' for the study proper).
        exp3_base: Options of the Exp. 3 runs, or None to skip them.
        reuse: Results already computed, keyed like :func:`variants` (and
            'exp3 torque', 'exp3 torque+observer'), not run again.
        jobs: Worker processes for the runs still to do.
    """
    reuse = dict(reuse or {})
    planned = {name: ('exp2', opt) for name, opt in variants(base).items()}
    if exp3_base is not None:
        for name, over in (('torque', {}), ('torque+observer', OBSERVER)):
            planned[f'exp3 {name}'] = ('exp3', exp3_base.replace(
                platform_mode='torque', config_overrides=over, label=name))
    todo = [key for key in planned if key not in reuse]
    done = run_parallel([planned[k] for k in todo], jobs, sys.stderr)
    results: dict[str, RunResult] = {**{k: reuse[k] for k in planned if k in reuse},
                                     **dict(zip(todo, done, strict=True))}
    ratios = {}
    for name in ('torque', 'torque+observer'):
        ratios[name] = {
            k: results[name].metrics[k] / max(results['velocity'].metrics[k], 1e-12)
            for k in ('rmse_trans_m', 'rmse_rot_rad')
        }
    doc = {
        'study': 'torque_gap',
        'terrain': base.terrain,
        'goal_ratio': GOAL_RATIO,
        'exp2': {name: results[name].to_dict() for name in variants(base)},
        'ratios_to_velocity': ratios,
        'goal_met': {name: all(v <= GOAL_RATIO for v in r.values())
                     for name, r in ratios.items()},
    }
    if exp3_base is not None:
        e3 = {name: results[f'exp3 {name}'] for name in ('torque', 'torque+observer')}
        doc['exp3'] = {name: r.to_dict() for name, r in e3.items()}
        doc['exp3_platform_yield'] = {
            name: {p: r.extra['pushes'][p] for p in YIELD_PUSHES if p in r.extra['pushes']}
            for name, r in e3.items()
        }
    doc['_results'] = results
    return doc


def format_study(doc: dict) -> str:
    """Return the study's tables as text."""
    lines = [
        f'torque-gap study (terrain={doc["terrain"]}; this simulation, ground truth; '
        f'goal: torque RMSE <= {doc["goal_ratio"]} x velocity RMSE)',
        f'{"run":<18} {"rmse_trans":>11} {"rmse_rot":>11} {"max_trans":>11} {"final_trans":>12}'
        f' {"trans ratio":>12} {"rot ratio":>10}',
    ]
    for name, d in doc['exp2'].items():
        m = d['metrics']
        r = doc['ratios_to_velocity'].get(name)
        rt = f'{r["rmse_trans_m"]:.2f}' if r else '1 (ref)'
        rr = f'{r["rmse_rot_rad"]:.2f}' if r else '1 (ref)'
        lines.append(
            f'{name:<18} {display_value("rmse_trans_m", m["rmse_trans_m"]):>11} '
            f'{display_value("rmse_rot_rad", m["rmse_rot_rad"]):>11} '
            f'{display_value("max_trans_m", m["max_trans_m"]):>11} '
            f'{display_value("final_trans_m", m["final_trans_m"]):>12} {rt:>12} {rr:>10}'
        )
    lines.append('paper (real rover): torque/velocity = 2.2 (4.8 cm vs 2.2 cm, 9.9 vs 4.6 deg)')
    for name, met in doc['goal_met'].items():
        lines.append(f'{name}: translational and rotational RMSE within {doc["goal_ratio"]} x '
                     f'velocity mode: {"yes" if met else "no"}')
    if 'exp3_platform_yield' in doc:
        lines.append('exp3 (torque mode): platform yield under the platform pushes')
        lines.append(f'{"run":<18} {"push":>5} {"shift along force":>18} {"mean speed":>10} '
                     f'{"peak ee err":>12} {"ee err +3 s":>12}')
        for name, pushes in doc['exp3_platform_yield'].items():
            for p, v in pushes.items():
                rec = v['recovered_trans_m']
                lines.append(
                    f'{name:<18} {p:>5} {v["platform_shift_along_force_m"] * 100:>15.2f} cm '
                    f'{v["platform_mean_speed_mps"] * 100:>6.2f} cm/s '
                    f'{display_value("peak_trans_m", v["peak_trans_m"]):>12} '
                    f'{display_value("recovered_trans_m", rec):>12}'
                )
    return '\n'.join(lines)


def plot_study(doc: dict, out_dir: Path) -> list[Path]:
    """Figures of the study: RMSE bars and error curves of the three Exp. 2 runs."""
    results = doc['_results']
    names = ('torque', 'torque+observer', 'velocity')
    out = [
        plots.rmse_bars('exp2', {n: results[n].metrics for n in names},
                        Path(out_dir) / 'torque_gap_rmse.png',
                        {n: results[n].metrics_odometry for n in names}),
        plots.task_error_comparison({n: results[n].log for n in names},
                                    Path(out_dir) / 'torque_gap_errors.png'),
        plots.kinematic_parameters({n: results[n].log for n in names},
                                   Path(out_dir) / 'torque_gap_kinematic_parameters.png',
                                   title='Torque-gap study: v_ref, β_ref, κ_ref and measured'),
    ]
    for name in ('torque', 'torque+observer'):
        key = f'exp3 {name}'
        if key in results:
            exp3 = get_experiment('exp3')
            pushes = exp3.disturbances(results[key].options).pulses
            tag = name.replace('+', '_')
            out.append(plots.kinematic_parameters(
                {key: results[key].log}, Path(out_dir) / f'torque_gap_exp3_{tag}_kinematic.png',
                pushes, title=f'Exp. 3 ({name}): kinematic parameters'))
    return out


def public(doc: dict) -> dict:
    """Return the study document without the in-memory results."""
    return {k: v for k, v in doc.items() if not k.startswith('_')}


def main_print(doc: dict, stream=None) -> None:
    """Print the study's tables (to ``stream``, default stdout)."""
    stream = sys.stdout if stream is None else stream
    stream.write('\n' + format_study(doc) + '\n')
    stream.flush()
