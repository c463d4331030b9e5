"""The experiments by name."""

from __future__ import annotations

from rover_wbc.exceptions import ConfigError
from rover_wbc.experiments.exp1 import Exp1
from rover_wbc.experiments.exp2 import Exp2
from rover_wbc.experiments.exp3 import Exp3
from rover_wbc.experiments.experiment import Experiment

EXPERIMENTS: dict[str, type[Experiment]] = {'exp1': Exp1, 'exp2': Exp2, 'exp3': Exp3}
"""Experiment classes by name."""


def get_experiment(name: str) -> Experiment:
    """Return a new instance of the experiment ``name``.

    Raises:
        ConfigError: If there is no such experiment.
    """
    try:
        return EXPERIMENTS[name]()
    except KeyError:
        raise ConfigError(f'unknown experiment {name!r}; expected one of '
                          f'{sorted(EXPERIMENTS)}') from None


def run_quietly(name: str, options):
    """Run experiment ``name`` once with ``options`` and no progress display (worker entry)."""
    return get_experiment(name).run(options, progress_stream=None)


def run_parallel(tasks: list, jobs: int = 1, stream=None) -> list:
    """Run ``[(experiment name, RunOptions), ...]``; return the results in the same order.

    With ``jobs`` > 1 (and more than one task) the runs go to that many worker
    processes ('spawn' start method, no progress display); else they run here,
    with the progress display of each run's options.

    Args:
        tasks: Experiment names and options.
        jobs: Number of worker processes.
        stream: Where a line is written when a parallel run finishes (None: nowhere).
    """
    if jobs <= 1 or len(tasks) <= 1:
        return [get_experiment(name).run(opt) for name, opt in tasks]
    from concurrent.futures import ProcessPoolExecutor
    import multiprocessing

    ctx = multiprocessing.get_context('spawn')
    with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=ctx) as pool:
        futures = [pool.submit(run_quietly, name, opt.replace(progress=False))
                   for name, opt in tasks]
        results = []
        for (name, opt), fut in zip(tasks, futures, strict=True):
            results.append(fut.result())
            if stream is not None:
                stream.write(f'{name} {opt.name}: done\n')
                stream.flush()
    return results
