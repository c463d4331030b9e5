"""What the hardware backend reports about its buses: :class:`BusFaultReport`, :class:`BusReport`.

Both are frozen values built by
:class:`~rover_wbc.hardware.bridge.hardware_backend.HardwareBackend` and
turned into ``/diagnostics`` entries by
:mod:`rover_wbc.hardware.bridge.bridge_diagnostics`.
"""

from __future__ import annotations

import dataclasses
import enum

ETHERCAT_BUS = 'ethercat'
"""Name of the wheel-module bus (four steering and four wheel drives over EtherCAT)."""
CAN_BUS = 'can'
"""Name of the arm bus (six Jaco2 joint drives over CANopen)."""
BUSES = (ETHERCAT_BUS, CAN_BUS)
"""The buses of the hardware backend, in reporting order."""


class BusState(enum.Enum):
    """State of one bus as the bridge sees it."""

    STOPPED = 'stopped'
    """Not started, or closed."""
    RUNNING = 'running'
    """Cycling, commands applied."""
    SAFE_STOP = 'safe_stop'
    """Cycling, the safe stop applied (watchdog, a fault on the other bus, no command yet)."""
    FAULT = 'fault'
    """Faulted: in its own safe state, commands refused until a successful reset."""
    RESETTING = 'resetting'
    """A reset of this bus is in progress."""


@dataclasses.dataclass(frozen=True)
class BusFaultReport:
    """A bus fault, naming the device.

    Attributes:
        bus: :data:`ETHERCAT_BUS` or :data:`CAN_BUS`.
        device: The device at fault: a joint name (``drive_fl``), a CAN drive
            (``j2n6s300_joint_3 (node 3 on can0)``), or the interface / bus
            when no single device can be blamed.
        reason: What happened, with the numbers (working counter, statusword,
            heartbeat age...).
        stamp_s: ``time.monotonic()`` when the bridge learnt of the fault, s.
    """

    bus: str
    device: str
    reason: str
    stamp_s: float

    def message(self) -> str:
        """One line naming the bus and the device."""
        return f'{self.bus} fault on {self.device}: {self.reason}'


@dataclasses.dataclass(frozen=True)
class BusReport:
    """Health of one bus.

    Attributes:
        bus: :data:`ETHERCAT_BUS` or :data:`CAN_BUS`.
        hardware_id: Network interface (EtherCAT) or CAN channel(s).
        state: The bus state.
        fault: The outstanding fault, or None.
        warning: A non-fatal condition (a refused wheel-mode switch, cycle
            overruns), or ''.
        values: Further key/value pairs for ``/diagnostics`` (strings).
    """

    bus: str
    hardware_id: str
    state: BusState
    fault: BusFaultReport | None = None
    warning: str = ''
    values: tuple = ()
