"""Command line: ``python -m rover_wbc.experiments <command>`` (exp1, exp2, exp3, ...).

Commands: exp1, exp2, exp3, torque-gap, robustness, all, table. See docs/experiments.md.
Examples::

    python -m rover_wbc.experiments exp1                       # rigid and soil
    python -m rover_wbc.experiments exp2 --platform-mode velocity --terrain soil
    python -m rover_wbc.experiments exp3 --plots out/exp3 --json out/exp3.json
    python -m rover_wbc.experiments exp2 --trajectory config/trajectories/exp2_cartesian.yaml
    python -m rover_wbc.experiments torque-gap
    python -m rover_wbc.experiments robustness --experiment exp2 -n 8 --jobs 2
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys

import yaml

from rover_wbc.exceptions import ConfigError, RoverWbcError
from rover_wbc.experiments import report, robustness, torque_gap
from rover_wbc.experiments.experiment import PLATFORM_MODES, TERRAINS, RunOptions
from rover_wbc.experiments.metrics import write_json
from rover_wbc.experiments.registry import EXPERIMENTS, get_experiment, run_parallel


def _override(text: str) -> tuple[str, object]:
    if '=' not in text:
        raise argparse.ArgumentTypeError(f'expected NAME=VALUE, got {text!r}')
    name, value = text.split('=', 1)
    return name.strip(), yaml.safe_load(value)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument('--platform-mode', choices=PLATFORM_MODES,
                   help="platform interface (default: the experiment's: exp1 torque, exp2 "
                        'both, exp3 torque)')
    p.add_argument('--terrain', choices=TERRAINS,
                   help='terrain preset (default: exp1 both, exp2 and exp3 soil)')
    p.add_argument('--seed', type=int, default=0, help='simulator seed (default 0)')
    p.add_argument('--duration', type=float,
                   help='simulated time in s; the reference is shortened to fit')
    p.add_argument('--trajectory', type=Path,
                   help='track this trajectory YAML file (docs/trajectories.md) instead')
    p.add_argument('--json', type=Path, help='metrics JSON file (default '
                   'out/experiments/<name>.json; a folder for "all")')
    p.add_argument('--plots', type=Path, help='folder for the PNG figures (default '
                   'out/experiments/<name>/; "all" adds <name>/)')
    p.add_argument('--no-plots', action='store_true', help='write no figures')
    p.add_argument('--set', dest='overrides', type=_override, action='append', default=[],
                   metavar='NAME=VALUE',
                   help='controller parameter on top of the preset, e.g. wgc.model=observer')
    p.add_argument('--noise-scale', type=float, default=0.0,
                   help='sensor noise, multiple of the default noise (default 0)')
    p.add_argument('--payload', type=float, default=0.0,
                   help='unmodelled payload on the last arm link, kg')
    p.add_argument('--record-every', type=int, default=5,
                   help='record every n-th 1 ms cycle for metrics and plots (default 5)')
    p.add_argument('--quiet', action='store_true', help='no progress display')


def _base_options(args, platform_mode: str, terrain: str) -> RunOptions:
    return RunOptions(
        platform_mode=platform_mode,
        terrain=terrain,
        seed=args.seed,
        duration=args.duration,
        trajectory_file=args.trajectory,
        config_overrides=dict(args.overrides),
        payload_mass=args.payload,
        noise_scale=args.noise_scale,
        record_every=args.record_every,
        progress=not args.quiet,
    )


def _outputs(args, name: str) -> tuple[Path, Path | None]:
    """JSON file and figure folder of ``name``; for 'all', --json and --plots are folders."""
    if args.command == 'all':
        json_path = (args.json or report.DEFAULT_OUTPUT) / f'{name}.json'
        plots_dir = (args.plots or report.DEFAULT_OUTPUT) / name
    else:
        json_path = args.json or report.DEFAULT_OUTPUT / f'{name}.json'
        plots_dir = args.plots or report.DEFAULT_OUTPUT / name
    return json_path, None if args.no_plots else plots_dir


def run_experiment(name: str, args) -> list:
    """Run one experiment's default (or selected) modes and terrains; print and save."""
    exp = get_experiment(name)
    modes = (args.platform_mode,) if args.platform_mode else exp.default_platform_modes
    terrains = (args.terrain,) if args.terrain else exp.default_terrains
    print(f'{name}: {exp.title}', flush=True)
    options = [_base_options(args, mode, terrain) for terrain in terrains for mode in modes]
    results = run_parallel([(name, o) for o in options], getattr(args, 'jobs', 1), sys.stderr)
    report.print_tables(results)
    json_path, plots_dir = _outputs(args, name)
    report.save(exp, results, json_path, plots_dir)
    return results


def run_torque_gap(args, reuse=None) -> dict:
    """Run the torque-gap study (exp2 three ways on soil, exp3 with and without observer)."""
    terrain = args.terrain or 'soil'
    base = _base_options(args, 'torque', terrain)
    exp3_base = base.replace(duration=None, trajectory_file=None)
    if args.duration is not None:
        exp3_base = exp3_base.replace(duration=args.duration)
    doc = torque_gap.run_study(base, exp3_base, reuse=reuse, jobs=getattr(args, 'jobs', 1))
    torque_gap.main_print(doc)
    json_path, plots_dir = _outputs(args, 'torque_gap')
    write_json(json_path, torque_gap.public(doc))
    print(f'metrics JSON: {json_path}')
    if plots_dir is not None:
        paths = torque_gap.plot_study(doc, plots_dir)
        print(f'{len(paths)} figures in {plots_dir}/')
    return doc


def run_robustness(args) -> dict:
    """Run the randomized repetitions and print the error distribution."""
    exp = get_experiment(args.experiment)
    mode = args.platform_mode or exp.default_platform_modes[0]
    terrain = args.terrain or exp.default_terrains[-1]
    base = _base_options(args, mode, terrain)
    rnd = robustness.Randomization(
        friction_spread=args.friction_spread, payload_max=args.payload_max,
        noise_min=args.noise_min, noise_max=args.noise_max)
    study = robustness.run_study(args.experiment, base, args.n, args.jobs, args.seed, rnd)
    print(robustness.format_distribution(study))
    json_path = args.json or report.DEFAULT_OUTPUT / f'robustness_{args.experiment}.json'
    write_json(json_path, study)
    print(f'metrics JSON: {json_path}')
    return study


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of the command."""
    parser = argparse.ArgumentParser(
        prog='python -m rover_wbc.experiments',
        description="The paper's experiments in simulation (MuJoCo, no ROS), side by side "
                    "with the paper's numbers.")
    sub = parser.add_subparsers(dest='command', required=True)
    for name, klass in EXPERIMENTS.items():
        _common(sub.add_parser(name, help=klass.title))
    _common(sub.add_parser('torque-gap', help='beyond the paper: exp2 on soil with a tau_wgc '
                           'observer vs without vs velocity mode, and exp3 yield'))
    _common(sub.add_parser('all', help='exp1, exp2, exp3 and the torque-gap study'))
    for name in tuple(EXPERIMENTS) + ('torque-gap', 'all'):
        sub.choices[name].add_argument(
            '--jobs', type=int, default=1,
            help='run the modes/terrains of an experiment in this many processes (default 1)')
    r = sub.add_parser('robustness', help='repeat an experiment with randomized friction, '
                       'payload and sensor noise, in parallel processes')
    _common(r)
    r.add_argument('--experiment', choices=sorted(EXPERIMENTS), default='exp2')
    r.add_argument('-n', type=int, default=8, help='number of trials (default 8)')
    r.add_argument('--jobs', type=int, default=2, help='worker processes (default 2)')
    r.add_argument('--friction-spread', type=float, default=0.3,
                   help='relative friction spread (default 0.3 = ±30 %%)')
    r.add_argument('--payload-max', type=float, default=1.0, help='largest payload, kg')
    r.add_argument('--noise-min', type=float, default=0.5, help='smallest noise scale')
    r.add_argument('--noise-max', type=float, default=2.0, help='largest noise scale')
    t = sub.add_parser('table', help='print the results of metrics JSON files as a markdown '
                       'table (ground truth, odometry in parentheses)')
    t.add_argument('files', nargs='+', type=Path)
    return parser


def print_table(files) -> None:
    """Print the markdown table of experiment JSON files."""
    import json

    print(report.MARKDOWN_HEADER)
    for f in files:
        try:
            doc = json.loads(Path(f).read_text(encoding='utf-8'))
        except (OSError, ValueError) as exc:
            raise ConfigError(f'{f}: cannot read metrics JSON: {exc}') from exc
        if 'exp2' in doc and doc.get('study') == 'torque_gap':
            runs = list(doc['exp2'].values()) + list(doc.get('exp3', {}).values())
            doc = {'runs': runs}
        for row in report.markdown_rows(doc):
            print(row)


def main(argv=None) -> int:
    """Run the command; return the exit status (2 on bad input)."""
    args = build_parser().parse_args(argv)
    try:
        if args.command in EXPERIMENTS:
            run_experiment(args.command, args)
        elif args.command == 'torque-gap':
            run_torque_gap(args)
        elif args.command == 'robustness':
            run_robustness(args)
        elif args.command == 'table':
            print_table(args.files)
        else:  # all
            reuse = {}
            for name in EXPERIMENTS:
                for r in run_experiment(name, args):
                    if name == 'exp2' and r.options.terrain == (args.terrain or 'soil'):
                        reuse[r.options.platform_mode] = r
                    if name == 'exp3' and r.options.terrain == (args.terrain or 'soil'):
                        reuse[f'exp3 {r.options.platform_mode}'] = r
            run_torque_gap(args, reuse=reuse)
    except RoverWbcError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
