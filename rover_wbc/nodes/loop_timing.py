"""Control-loop timing statistics: period and compute-time percentiles, overruns.

:class:`LoopTiming` keeps the last ``window`` cycle periods and compute times
in two ring buffers (preallocated, no allocation per cycle) and counts
overruns over the whole run. Percentiles are recomputed on demand by
:meth:`LoopTiming.summary`, which the node calls at a low rate; the cached
:class:`TimingSummary` is what goes into every ControllerState message.

Overrun definition (as in rover_wbc_msgs/ControllerState): a cycle whose period
(the time since the previous cycle started) exceeded ``overrun_factor`` (1.25)
nominal periods. When the loop is driven by the state messages (lockstep
simulation), the wall-clock period follows the simulator, not the controller,
so there a cycle counts as an overrun when its compute time exceeded one
nominal period instead (it would have missed a real-time deadline).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rover_wbc.exceptions import ConfigError


@dataclasses.dataclass(frozen=True)
class TimingSummary:
    """Loop timing over the sliding window, all in s.

    Attributes:
        period_p50: Median cycle period, s.
        period_p99: 99th percentile of the cycle period, s.
        period_max: Largest cycle period in the window, s.
        compute_p50: Median compute time of one cycle, s.
        compute_p99: 99th percentile of the compute time, s.
        compute_max: Largest compute time in the window, s.
        rate: Mean loop rate over the window, Hz (0 before two cycles).
        overruns: Overrun cycles since start (see the module docstring).
        cycles: Cycles run since start.
    """

    period_p50: float = 0.0
    period_p99: float = 0.0
    period_max: float = 0.0
    compute_p50: float = 0.0
    compute_p99: float = 0.0
    compute_max: float = 0.0
    rate: float = 0.0
    overruns: int = 0
    cycles: int = 0


class LoopTiming:
    """Ring-buffered cycle timing of a periodic loop.

    Args:
        nominal_period: Nominal cycle period T, s (> 0).
        window: Number of recent cycles the percentiles cover (>= 10).
        overrun_factor: A period above ``overrun_factor * T`` is an overrun (> 1).
        count_compute_overruns: True when the loop is triggered by incoming
            messages: then a compute time above T is the overrun criterion.

    Raises:
        ConfigError: On a non-positive period, a too small window or factor.
    """

    def __init__(
        self,
        nominal_period: float,
        window: int = 2000,
        overrun_factor: float = 1.25,
        count_compute_overruns: bool = False,
    ) -> None:
        if not np.isfinite(nominal_period) or nominal_period <= 0.0:
            raise ConfigError(f'nominal_period must be > 0 s, got {nominal_period!r}')
        if int(window) < 10:
            raise ConfigError(f'window must be >= 10 cycles, got {window!r}')
        if not overrun_factor > 1.0:
            raise ConfigError(f'overrun_factor must be > 1, got {overrun_factor!r}')
        self._period_nominal = float(nominal_period)
        self._threshold = float(overrun_factor) * self._period_nominal
        self._compute_mode = bool(count_compute_overruns)
        self._periods = np.zeros(int(window))
        self._computes = np.zeros(int(window))
        self._n_periods = 0
        self._n_computes = 0
        self._last_start: float | None = None
        self._overruns = 0
        self._cycles = 0
        self._summary = TimingSummary()

    @property
    def nominal_period(self) -> float:
        """Nominal cycle period T, s."""
        return self._period_nominal

    @property
    def overruns(self) -> int:
        """Overrun cycles since start (or since :meth:`reset`)."""
        return self._overruns

    @property
    def cycles(self) -> int:
        """Cycles recorded since start (or since :meth:`reset`)."""
        return self._cycles

    @property
    def last_summary(self) -> TimingSummary:
        """The summary computed by the latest :meth:`summary` call."""
        return self._summary

    def reset(self) -> None:
        """Forget all samples and counters."""
        self._n_periods = 0
        self._n_computes = 0
        self._last_start = None
        self._overruns = 0
        self._cycles = 0
        self._summary = TimingSummary()

    def start_cycle(self, t_start: float) -> None:
        """Record the start of a cycle at monotonic time ``t_start`` (s)."""
        if self._last_start is not None:
            period = t_start - self._last_start
            self._periods[self._n_periods % self._periods.size] = period
            self._n_periods += 1
            if not self._compute_mode and period > self._threshold:
                self._overruns += 1
        self._last_start = t_start

    def end_cycle(self, t_end: float) -> None:
        """Record the end of the cycle started last, at monotonic time ``t_end`` (s)."""
        if self._last_start is None:
            return
        compute = t_end - self._last_start
        self._computes[self._n_computes % self._computes.size] = compute
        self._n_computes += 1
        self._cycles += 1
        if self._compute_mode and compute > self._period_nominal:
            self._overruns += 1

    def summary(self) -> TimingSummary:
        """Compute and cache the percentiles over the current window.

        Percentiles are order statistics (the lower of the two nearest
        ranks), found with ``np.partition`` in linear time: about 30 µs for a
        window of 2000 cycles, cheap enough to run inside the control thread.
        """
        n_p = min(self._n_periods, self._periods.size)
        n_c = min(self._n_computes, self._computes.size)
        if n_p:
            p50, p99, p_max = _order_statistics(self._periods[:n_p])
            mean = float(self._periods[:n_p].mean())
            rate = 1.0 / mean if mean > 0.0 else 0.0
        else:
            p50 = p99 = p_max = rate = 0.0
        if n_c:
            c50, c99, c_max = _order_statistics(self._computes[:n_c])
        else:
            c50 = c99 = c_max = 0.0
        self._summary = TimingSummary(
            period_p50=p50,
            period_p99=p99,
            period_max=p_max,
            compute_p50=c50,
            compute_p99=c99,
            compute_max=c_max,
            rate=rate,
            overruns=self._overruns,
            cycles=self._cycles,
        )
        return self._summary


def _order_statistics(values: np.ndarray) -> tuple[float, float, float]:
    """Return the p50, p99 (lower nearest rank) and maximum of ``values`` (n >= 1)."""
    n = values.size
    k50, k99 = (n - 1) // 2, int(0.99 * (n - 1))
    part = np.partition(values, (k50, k99, n - 1))
    return float(part[k50]), float(part[k99]), float(part[n - 1])
