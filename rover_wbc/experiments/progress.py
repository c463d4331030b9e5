"""A one-line progress display on stderr: simulated time, fraction and real-time factor."""

from __future__ import annotations

import sys
import time


class ProgressDisplay:
    """Prints ``label [#####.....] 12.3/60.0 s  x4.1 real time`` to a stream.

    On a terminal the line is rewritten in place (carriage return) at most
    every ``interval`` seconds of wall time; elsewhere (CI logs, files) a new
    line is printed at every further 10 % of the run.

    Args:
        label: Text in front of the bar.
        total: Simulated duration of the run, s (> 0).
        stream: Where to write (default ``sys.stderr``); None disables output.
        interval: Minimum wall time between terminal updates, s.
    """

    def __init__(self, label: str, total: float, stream=sys.stderr, interval: float = 0.25):
        self._label = label
        self._total = max(float(total), 1e-9)
        self._stream = stream
        self._interval = interval
        self._tty = bool(stream is not None and getattr(stream, 'isatty', lambda: False)())
        self._t0 = time.perf_counter()
        self._last_wall = -1e9
        self._last_decile = -1

    def _line(self, t_sim: float) -> str:
        frac = min(max(t_sim / self._total, 0.0), 1.0)
        n = int(round(30 * frac))
        wall = time.perf_counter() - self._t0
        rtf = t_sim / wall if wall > 0 else 0.0
        return (f'{self._label} [{"#" * n}{"." * (30 - n)}] {t_sim:6.1f}/{self._total:.1f} s '
                f' x{rtf:.1f} real time')

    def update(self, t_sim: float) -> None:
        """Report that the run has reached simulated time ``t_sim`` (s)."""
        if self._stream is None:
            return
        if self._tty:
            now = time.perf_counter()
            if now - self._last_wall >= self._interval:
                self._last_wall = now
                self._stream.write('\r' + self._line(t_sim))
                self._stream.flush()
            return
        decile = int(10 * min(max(t_sim / self._total, 0.0), 1.0))
        if decile > self._last_decile:
            self._last_decile = decile
            self._stream.write(self._line(t_sim) + '\n')
            self._stream.flush()

    def close(self, t_sim: float) -> float:
        """Print the final line and return the wall time of the run in s."""
        wall = time.perf_counter() - self._t0
        if self._stream is not None:
            end = '\r' if self._tty else ''
            self._stream.write(end + self._line(t_sim) + f'  ({wall:.1f} s wall)\n')
            self._stream.flush()
        return wall
