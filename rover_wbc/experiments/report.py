"""Printing and saving the results of experiment runs: tables, JSON, figures."""

from __future__ import annotations

from pathlib import Path
import sys

from rover_wbc.experiments.comparison_table import comparison_table
from rover_wbc.experiments.experiment import Experiment, RunResult
from rover_wbc.experiments.metrics import write_json

DEFAULT_OUTPUT = Path('out') / 'experiments'
"""Where JSON and figures go unless the command line says otherwise (relative to cwd)."""

PRIMARY = {'exp1': ('torque', 'soil'), 'exp2': ('torque', 'soil'), 'exp3': ('torque', 'soil')}
"""The run whose fields go to the top level of an experiment's JSON: the paper's own
condition (Exp. 1 on volcanic soil; Exp. 2's headline torque-mode run; Exp. 3 in torque mode)."""


def experiment_document(experiment: Experiment, results: list[RunResult]) -> dict:
    """Return the JSON document of an experiment's runs.

    The top level holds the fields of one run (``experiment``,
    ``platform_mode``, ``terrain``, ``metrics``, ...): the run matching
    :data:`PRIMARY` if there is one, else the first; ``runs`` lists every
    run's document.
    """
    docs = [r.to_dict() for r in results]
    mode, terrain = PRIMARY.get(experiment.name, (None, None))
    primary = next((d for d in docs if d['platform_mode'] == mode and d['terrain'] == terrain
                    and not d['config_overrides']), docs[0])
    out = dict(primary)
    out['title'] = experiment.title
    out['runs'] = docs
    return out


def print_tables(results: list[RunResult], stream=None) -> None:
    """Print the sim-versus-paper table of every run (to ``stream``, default stdout)."""
    stream = sys.stdout if stream is None else stream
    for r in results:
        stream.write('\n' + comparison_table(
            r.experiment, r.options.platform_mode, r.options.terrain, r.metrics,
            r.metrics_odometry) + '\n')
        if r.options.config_overrides:
            stream.write(f'  (controller overrides: {dict(r.options.config_overrides)})\n')
        meta = r.log.meta
        stream.write(f'  {meta["duration_s"]:.1f} s simulated in {meta["wall_time_s"]:.1f} s '
                     f'(x{meta["real_time_factor"]:.1f} real time)\n')
    stream.flush()


def save(experiment: Experiment, results: list[RunResult], json_path: Path | None,
         plots_dir: Path | None, stream=None) -> dict:
    """Write the JSON document and the figures; print where they are; return the document."""
    stream = sys.stdout if stream is None else stream
    doc = experiment_document(experiment, results)
    if json_path is not None:
        write_json(json_path, doc)
        stream.write(f'metrics JSON: {json_path}\n')
    if plots_dir is not None:
        paths = experiment.plot(results, Path(plots_dir))
        stream.write(f'{len(paths)} figures in {plots_dir}/\n')
    stream.flush()
    return doc


def markdown_rows(doc: dict) -> list[str]:
    """Return markdown table rows (one per run) of an experiment's JSON document.

    Columns: experiment, platform mode, terrain, simulated time, controller overrides, then
    RMSE / max / final of translation (cm) and rotation (deg), ground truth
    with the odometry-based value in parentheses.
    """
    from rover_wbc.experiments.comparison_table import display_value

    rows = []
    for run in doc.get('runs', [doc]):
        m, o = run['metrics'], run['metrics_odometry']
        cells = [run['experiment'], run['platform_mode'], run['terrain'],
                 f"{run['run']['duration_s']:.1f} s",
                 ', '.join(f'{k}={v}' for k, v in run['config_overrides'].items()) or '-']
        for key in ('rmse_trans_m', 'max_trans_m', 'final_trans_m', 'rmse_rot_rad',
                    'max_rot_rad', 'final_rot_rad'):
            cells.append(f'{display_value(key, m[key])} ({display_value(key, o[key])})')
        rows.append('| ' + ' | '.join(cells) + ' |')
    return rows


MARKDOWN_HEADER = (
    '| exp | platform | terrain | sim time | overrides | RMSE trans | max trans | final trans | '
    'RMSE rot | max rot | final rot |\n|---|---|---|---|---|---|---|---|---|---|---|'
)
"""Header of :func:`markdown_rows` tables."""
