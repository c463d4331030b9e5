"""Time series recorded during a closed-loop run.

:class:`Recorder` fills preallocated arrays, one per named channel, every
recorded cycle; :class:`RunLog` is the frozen result that metrics and plots
read. Channel shapes are fixed by the first sample.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rover_wbc.exceptions import ConfigError, ShapeError


@dataclasses.dataclass(frozen=True)
class RunLog:
    """The recorded channels of one run.

    Attributes:
        t: Sample times, shape (N,), s.
        channels: ``{name: array (N, ...)}``, read-only.
        meta: Free-form description of the run (experiment, mode, terrain...).
    """

    t: np.ndarray
    channels: dict
    meta: dict

    def __getitem__(self, name: str) -> np.ndarray:
        """Return channel ``name``.

        Raises:
            ConfigError: If there is no such channel.
        """
        try:
            return self.channels[name]
        except KeyError:
            raise ConfigError(
                f'run log has no channel {name!r}; it has {sorted(self.channels)}'
            ) from None

    def __contains__(self, name: str) -> bool:
        """Return whether channel ``name`` was recorded."""
        return name in self.channels

    def between(self, t_from: float, t_to: float) -> np.ndarray:
        """Return the boolean mask of samples with ``t_from <= t <= t_to``."""
        return (self.t >= t_from) & (self.t <= t_to)


class Recorder:
    """Preallocated per-channel storage for up to ``capacity`` samples.

    Args:
        capacity: Maximum number of samples.

    Raises:
        ConfigError: If ``capacity`` is not a positive integer.
    """

    def __init__(self, capacity: int) -> None:
        if int(capacity) != capacity or capacity <= 0:
            raise ConfigError(f'capacity: expected a positive integer, got {capacity!r}')
        self._capacity = int(capacity)
        self._t = np.empty(self._capacity)
        self._data: dict[str, np.ndarray] = {}
        self._n = 0

    def __len__(self) -> int:
        """Return the number of samples recorded so far."""
        return self._n

    def record(self, t: float, **values) -> None:
        """Append one sample: time ``t`` (s) and one value per channel.

        Every call must give the same channels with the same shapes.

        Raises:
            ConfigError: When full, or when the channel set changes.
            ShapeError: When a channel's shape changes.
        """
        k = self._n
        if k >= self._capacity:
            raise ConfigError(f'recorder is full ({self._capacity} samples)')
        if k == 0:
            for name, v in values.items():
                a = np.asarray(v, dtype=float)
                self._data[name] = np.empty((self._capacity,) + a.shape)
        elif values.keys() != self._data.keys():
            raise ConfigError(
                f'recorder: channels changed from {sorted(self._data)} to {sorted(values)}'
            )
        for name, v in values.items():
            buf = self._data[name]
            a = np.asarray(v, dtype=float)
            if a.shape != buf.shape[1:]:
                raise ShapeError(name, buf.shape[1:], a.shape)
            buf[k] = a
        self._t[k] = t
        self._n = k + 1

    def finish(self, meta: dict | None = None) -> RunLog:
        """Return the recorded samples as a :class:`RunLog` (read-only copies)."""
        n = self._n
        t = self._t[:n].copy()
        t.flags.writeable = False
        channels = {}
        for name, buf in self._data.items():
            a = buf[:n].copy()
            a.flags.writeable = False
            channels[name] = a
        return RunLog(t=t, channels=channels, meta=dict(meta or {}))
