"""Randomized repetitions in parallel processes: deterministic draws, distributions."""

import pytest

from rover_wbc.exceptions import ConfigError
from rover_wbc.experiments.experiment import RunOptions
from rover_wbc.experiments.robustness import Randomization, format_distribution, run_study


def test_draws_are_deterministic_per_trial_and_within_their_ranges():
    base = RunOptions(terrain='soil')
    rnd = Randomization(friction_spread=0.3, payload_max=1.0, noise_min=0.5, noise_max=2.0)
    a = [rnd.draw(base, 7, i) for i in range(20)]
    b = [rnd.draw(base, 7, i) for i in range(20)]
    assert a == b
    mus = [o.terrain_overrides['friction'] for o in a]
    assert all(0.6 * 0.7 <= mu <= 0.6 * 1.3 for mu in mus)  # soil preset: mu = 0.6
    assert len(set(mus)) == 20
    assert all(0.0 <= o.payload_mass <= 1.0 for o in a)
    assert all(0.5 <= o.noise_scale <= 2.0 for o in a)
    assert len({o.seed for o in a}) == 20
    with pytest.raises(ConfigError):
        Randomization(friction_spread=1.5)
    with pytest.raises(ConfigError):
        Randomization(noise_min=2.0, noise_max=1.0)


def test_two_trials_in_two_processes_give_a_distribution():
    base = RunOptions(platform_mode='torque', terrain='rigid', duration=2.5)
    study = run_study('exp1', base, n=2, jobs=2, seed=3, stream=None)
    assert [t['trial'] for t in study['trials']] == [0, 1]
    d = study['distribution']['rmse_x_m']
    assert d['n'] == 2 and d['min'] <= d['median'] <= d['p90'] <= d['max']
    values = sorted(t['metrics']['rmse_x_m'] for t in study['trials'])
    assert (d['min'], d['max']) == (values[0], values[1])
    # Different friction, payload and noise: the two runs differ.
    assert values[0] != values[1]
    text = format_distribution(study)
    assert 'rmse_x_m' in text and 'p90' in text
    with pytest.raises(ConfigError):
        run_study('exp1', base, n=0, jobs=1)
