"""Unit tests of the loop timing statistics (synthetic times, no clocks)."""

import numpy as np
import pytest

from rover_wbc.exceptions import ConfigError
from rover_wbc.nodes.loop_timing import LoopTiming


def run(timing, periods, computes):
    t = 100.0
    for period, compute in zip(periods, computes):
        t += period
        timing.start_cycle(t)
        timing.end_cycle(t + compute)
    return timing.summary()


def test_percentiles_and_overruns_timer_mode():
    timing = LoopTiming(0.001, window=1000)
    periods = np.full(1000, 0.001)
    periods[::100] = 0.002  # 10 overruns (> 1.25 ms)
    periods[5] = 0.00124  # late but not an overrun
    computes = np.full(1000, 0.0002)
    computes[7] = 0.0009
    s = run(timing, periods, computes)
    # the first start has no period; 999 periods are in the window
    assert s.period_p50 == pytest.approx(0.001)
    assert s.period_max == pytest.approx(0.002)
    assert s.compute_p50 == pytest.approx(0.0002)
    assert s.compute_max == pytest.approx(0.0009)
    assert s.overruns == 9  # periods[0] precedes the first start
    assert s.cycles == 1000
    assert s.rate == pytest.approx(1.0 / np.mean(periods[1:]))


def test_window_keeps_only_recent_cycles():
    timing = LoopTiming(0.001, window=10)
    run(timing, [0.005] * 20, [0.001] * 20)
    s = run(timing, [0.001] * 10, [0.0001] * 10)
    assert s.period_max == pytest.approx(0.001)
    assert s.compute_max == pytest.approx(0.0001)
    assert s.overruns == 19
    assert s.cycles == 30


def test_state_trigger_counts_compute_overruns():
    timing = LoopTiming(0.001, window=100, count_compute_overruns=True)
    s = run(timing, [0.05] * 10, [0.0005, 0.0011, 0.0005, 0.002, 0.0, 0, 0, 0, 0, 0])
    assert s.overruns == 2


def test_empty_summary_is_zero():
    s = LoopTiming(0.001).summary()
    assert s.period_p50 == 0.0 and s.cycles == 0 and s.rate == 0.0


@pytest.mark.parametrize('kwargs', [
    {'nominal_period': 0.0}, {'nominal_period': float('nan')},
    {'nominal_period': 0.001, 'window': 2}, {'nominal_period': 0.001, 'overrun_factor': 1.0},
])
def test_bad_configuration_refused(kwargs):
    with pytest.raises(ConfigError):
        LoopTiming(**kwargs)


def test_percentiles_are_lower_nearest_rank(rng):
    timing = LoopTiming(0.001, window=500)
    periods = rng.uniform(0.0009, 0.0015, size=501)
    computes = rng.uniform(0.0001, 0.0004, size=501)
    s = run(timing, periods, computes)
    # (periods are differences of accumulated times: equal up to rounding)
    assert s.period_p50 == pytest.approx(np.percentile(periods[1:], 50, method='lower'), 1e-9)
    assert s.period_p99 == pytest.approx(np.percentile(periods[1:], 99, method='lower'), 1e-9)
    assert s.compute_p99 == pytest.approx(np.percentile(computes[-500:], 99, method='lower'),
                                          1e-9)
    assert s.period_max == pytest.approx(periods[1:].max(), 1e-9)
