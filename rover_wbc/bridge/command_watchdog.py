"""Command watchdog of a bridge: stale commands mean the safe stop.

The bridge feeds the watchdog whenever a valid command arrives on one of its
channels (by default ``steering``, ``wheel`` and ``arm``, one per command
topic) and asks it every cycle whether the commands may be applied.

States:

* ``WAITING``: not every channel has been received yet (start-up, after
  :meth:`CommandWatchdog.reset`); commands are not applied; this is not a trip.
* ``ACTIVE``: every channel was received within ``timeout``; commands are applied.
* ``TRIPPED``: some channel is older than ``timeout``; the safe stop is
  applied. :class:`WatchdogCheck` reports ``tripped_now`` once per trip, so
  that the node warns once. With ``auto_resume`` (the simulator's default)
  the watchdog returns to ``ACTIVE`` by itself once every channel is fresh
  again; without it (the hardware's default) only :meth:`CommandWatchdog.resume`
  does, and only if every channel is fresh.

Ages are measured on the caller's clock (``now`` arguments, seconds): the
receipt time of the newest command of each channel, not its header stamp, so
clock offsets between processes do not matter.
"""

from __future__ import annotations

import dataclasses
import enum
import math

from rover_wbc.exceptions import ConfigError, check_scalar

COMMAND_CHANNELS = ('steering', 'wheel', 'arm')
"""Default channels, one per command topic (steering, wheel and arm_torque command)."""


class WatchdogStatus(enum.Enum):
    """State of a :class:`CommandWatchdog`."""

    WAITING = 'waiting'
    ACTIVE = 'active'
    TRIPPED = 'tripped'


@dataclasses.dataclass(frozen=True)
class WatchdogCheck:
    """Result of :meth:`CommandWatchdog.check`.

    Attributes:
        ok: True if the commands may be applied (status ACTIVE).
        status: The status after the check.
        tripped_now: True on the check that tripped the watchdog (warn once).
        resumed_now: True on the check that (auto-)resumed it.
        stale: Channels whose newest command is older than the timeout (or
            never came), in channel order.
    """

    ok: bool
    status: WatchdogStatus
    tripped_now: bool
    resumed_now: bool
    stale: tuple


class CommandWatchdog:
    """Tracks the age of each command channel (see the module docstring).

    Args:
        timeout: Maximum command age, s, > 0.
        channels: Channel names (non-empty, unique).
        auto_resume: Return to ACTIVE automatically once every channel is fresh.

    Raises:
        ConfigError: On a non-positive timeout or bad channel names.
    """

    def __init__(
        self, timeout: float, channels=COMMAND_CHANNELS, auto_resume: bool = True
    ) -> None:
        """Create a watchdog in the WAITING state."""
        self.timeout = timeout
        channels = tuple(channels)
        if not channels or len(set(channels)) != len(channels):
            raise ConfigError(f'watchdog channels: need unique names, got {channels!r}')
        self._channels = channels
        self.auto_resume = bool(auto_resume)
        self._trips = 0
        self.reset()

    @property
    def timeout(self) -> float:
        """Maximum command age, s."""
        return self._timeout

    @timeout.setter
    def timeout(self, value: float) -> None:
        value = check_scalar('watchdog timeout', value)
        if value <= 0.0:
            raise ConfigError(f'watchdog timeout: must be > 0 s, got {value}')
        self._timeout = value

    @property
    def channels(self) -> tuple:
        """The channel names."""
        return self._channels

    @property
    def status(self) -> WatchdogStatus:
        """The current status (as of the last check)."""
        return self._status

    @property
    def trip_count(self) -> int:
        """Number of trips since construction."""
        return self._trips

    def reset(self) -> None:
        """Forget every command: back to WAITING (no trip is reported)."""
        self._last = dict.fromkeys(self._channels, -math.inf)
        self._status = WatchdogStatus.WAITING

    def feed(self, channel: str, now: float) -> None:
        """Record a valid command on ``channel`` received at ``now`` (s).

        Raises:
            ConfigError: On an unknown channel.
        """
        if channel not in self._last:
            raise ConfigError(f'watchdog: unknown channel {channel!r}; known {self._channels}')
        self._last[channel] = float(now)

    def age(self, channel: str, now: float) -> float:
        """Age of the newest command on ``channel`` at ``now``, s (inf if none came)."""
        return float(now) - self._last[channel]

    def stale_channels(self, now: float) -> tuple:
        """Channels older than the timeout at ``now`` (or never received)."""
        return tuple(c for c in self._channels if now - self._last[c] > self._timeout)

    def check(self, now: float) -> WatchdogCheck:
        """Update the status at time ``now`` (s) and report it."""
        stale = self.stale_channels(now)
        tripped_now = resumed_now = False
        status = self._status
        if status is WatchdogStatus.WAITING:
            if not stale:
                status = WatchdogStatus.ACTIVE
        elif status is WatchdogStatus.ACTIVE:
            if stale:
                status = WatchdogStatus.TRIPPED
                tripped_now = True
                self._trips += 1
        elif not stale and self.auto_resume:
            status = WatchdogStatus.ACTIVE
            resumed_now = True
        self._status = status
        return WatchdogCheck(
            ok=status is WatchdogStatus.ACTIVE,
            status=status,
            tripped_now=tripped_now,
            resumed_now=resumed_now,
            stale=stale,
        )

    def trip(self) -> bool:
        """Force a trip (e.g. a lockstep timeout); returns True if it was not tripped before."""
        if self._status is WatchdogStatus.TRIPPED:
            return False
        self._status = WatchdogStatus.TRIPPED
        self._trips += 1
        return True

    def resume(self, now: float) -> bool:
        """Leave TRIPPED if every channel is fresh at ``now``; returns True on success.

        Returns True also when the watchdog is already ACTIVE; False while
        some channel is stale (the status is unchanged then).
        """
        if self.stale_channels(now):
            return False
        self._status = WatchdogStatus.ACTIVE
        return True
