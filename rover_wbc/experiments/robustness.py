"""Repeat an experiment with randomized terrain friction, payload mass and sensor noise.

Trial i of a study with base seed s draws its parameters from
``numpy.random.default_rng([s, i])``, so a trial's result does not depend on
how many trials run or in which process:

- terrain friction: the preset's μ times U(1 − friction_spread, 1 + friction_spread);
- payload: U(0, payload_max) kg on the arm's last link, unknown to the controller;
- sensor noise: U(noise_min, noise_max) times the simulator's default noise
  (:data:`rover_wbc.experiments.factory.SENSOR_NOISE_AT_SCALE_1`);
- simulator seed (grouser phases, noise samples): s·1000 + i.

Trials run in parallel worker processes (concurrent.futures with the
'spawn' start method); only the metrics come back. The distribution
(min / median / p90 / max) of every error metric is printed and written to
JSON.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor, as_completed
import dataclasses
import multiprocessing
import sys

import numpy as np

from rover_wbc.exceptions import ConfigError
from rover_wbc.experiments.comparison_table import display_value
from rover_wbc.experiments.experiment import RunOptions
from rover_wbc.experiments.metrics import distribution

METRIC_KEYS = ('rmse_trans_m', 'rmse_rot_rad', 'max_trans_m', 'max_rot_rad', 'final_trans_m',
               'final_rot_rad')
"""Metrics whose distribution is reported (plus the per-axis ones of Exp. 1)."""


@dataclasses.dataclass(frozen=True)
class Randomization:
    """Ranges of the randomized parameters.

    Attributes:
        friction_spread: Relative spread of the terrain friction (0.3: ±30 %).
        payload_max: Largest payload, kg.
        noise_min: Smallest sensor-noise scale.
        noise_max: Largest sensor-noise scale.
    """

    friction_spread: float = 0.3
    payload_max: float = 1.0
    noise_min: float = 0.5
    noise_max: float = 2.0

    def __post_init__(self) -> None:
        """Validate the ranges."""
        if not 0.0 <= self.friction_spread < 1.0:
            raise ConfigError(f'friction_spread must be in [0, 1), got {self.friction_spread}')
        if not self.payload_max >= 0.0:
            raise ConfigError(f'payload_max must be >= 0 kg, got {self.payload_max}')
        if not 0.0 <= self.noise_min <= self.noise_max:
            raise ConfigError(f'noise range must satisfy 0 <= min <= max, got '
                              f'[{self.noise_min}, {self.noise_max}]')

    def draw(self, base: RunOptions, seed: int, trial: int) -> RunOptions:
        """Return the options of trial ``trial`` (deterministic in ``seed`` and ``trial``)."""
        from sim_bridge.terrain import terrain_from_name

        rng = np.random.default_rng([int(seed), int(trial)])
        mu0 = terrain_from_name(base.terrain).friction
        friction = mu0 * rng.uniform(1.0 - self.friction_spread, 1.0 + self.friction_spread)
        payload = rng.uniform(0.0, self.payload_max)
        noise = rng.uniform(self.noise_min, self.noise_max)
        return base.replace(
            seed=int(seed) * 1000 + int(trial),
            terrain_overrides={**base.terrain_overrides, 'friction': float(friction)},
            payload_mass=float(payload),
            noise_scale=float(noise),
            progress=False,
            record_every=max(base.record_every, 5),
            label=f'trial {trial}',
        )


def run_trial(experiment_name: str, options: RunOptions, trial: int) -> dict:
    """Run one trial (in a worker process) and return its parameters and metrics."""
    from rover_wbc.experiments.registry import get_experiment

    result = get_experiment(experiment_name).run(options, progress_stream=None)
    return {
        'trial': trial,
        'seed': options.seed,
        'friction': options.terrain_overrides['friction'],
        'payload_mass_kg': options.payload_mass,
        'noise_scale': options.noise_scale,
        'metrics': result.metrics,
        'metrics_odometry': result.metrics_odometry,
        'wall_time_s': result.log.meta['wall_time_s'],
    }


def run_study(
    experiment_name: str,
    base: RunOptions,
    n: int,
    jobs: int,
    seed: int = 0,
    randomization: Randomization = Randomization(),
    stream=sys.stderr,
) -> dict:
    """Run ``n`` randomized trials in ``jobs`` processes; return trials and distributions.

    Raises:
        ConfigError: If ``n`` or ``jobs`` is not a positive integer.
    """
    for name, v in (('n', n), ('jobs', jobs)):
        if isinstance(v, bool) or int(v) != v or v < 1:
            raise ConfigError(f'{name}: expected a positive integer, got {v!r}')
    trials = [randomization.draw(base, seed, i) for i in range(n)]
    results = []
    ctx = multiprocessing.get_context('spawn')
    with ProcessPoolExecutor(max_workers=min(jobs, n), mp_context=ctx) as pool:
        futures = {pool.submit(run_trial, experiment_name, opt, i): i
                   for i, opt in enumerate(trials)}
        for fut in as_completed(futures):
            r = fut.result()
            results.append(r)
            if stream is not None:
                m = r['metrics']
                stream.write(
                    f'trial {r["trial"]:3d} done ({len(results)}/{n}): μ={r["friction"]:.2f} '
                    f'payload={r["payload_mass_kg"]:.2f} kg noise x{r["noise_scale"]:.2f}  '
                    f'rmse_trans={display_value("rmse_trans_m", m["rmse_trans_m"])} '
                    f'rmse_rot={display_value("rmse_rot_rad", m["rmse_rot_rad"])} '
                    f'({r["wall_time_s"]:.0f} s)\n')
                stream.flush()
    results.sort(key=lambda r: r['trial'])
    keys = [k for k in METRIC_KEYS + ('rmse_x_m', 'rmse_y_m', 'rmse_theta_rad')
            if k in results[0]['metrics']]
    dist = {k: distribution(r['metrics'][k] for r in results) for k in keys}
    dist_odom = {k: distribution(r['metrics_odometry'][k] for r in results) for k in keys}
    return {
        'experiment': experiment_name,
        'platform_mode': base.platform_mode,
        'terrain': base.terrain,
        'n': n,
        'jobs': jobs,
        'seed': seed,
        'randomization': dataclasses.asdict(randomization),
        'distribution': dist,
        'distribution_odometry': dist_odom,
        'trials': results,
    }


def format_distribution(study: dict) -> str:
    """Return the distribution table of a study."""
    head = f'{"metric":<16} {"min":>10} {"median":>10} {"p90":>10} {"max":>10}'
    lines = [
        f'robustness: {study["experiment"]}, platform={study["platform_mode"]}, '
        f'terrain={study["terrain"]}, {study["n"]} trials (ground truth; randomized friction '
        f'±{study["randomization"]["friction_spread"] * 100:.0f} %, payload 0-'
        f'{study["randomization"]["payload_max"]:g} kg, noise x'
        f'{study["randomization"]["noise_min"]:g}-{study["randomization"]["noise_max"]:g})',
        head,
        '-' * len(head),
    ]
    for k, d in study['distribution'].items():
        lines.append(f'{k:<16} ' + ' '.join(f'{display_value(k, d[q]):>10}'
                                            for q in ('min', 'median', 'p90', 'max')))
    return '\n'.join(lines)
