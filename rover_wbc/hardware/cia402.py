"""CiA 402 (IEC 61800-7-201) drive profile pieces that do not depend on the field bus.

The CiA 402 power state machine is driven by the master through the
controlword (object 0x6040) and reported by the drive in the statusword
(object 0x6041). This module decodes statuswords into :class:`PowerState`,
computes the controlword for the next transition towards
``OPERATION_ENABLED``, and provides :class:`Cia402Drive`, a small stateful
helper that also produces the rising edge on controlword bit 7 that a fault
reset needs. Everything here is pure Python on integers; the EtherCAT master
and the CANopen arm bus both use it.

Statusword bits (CiA 402, Table 30): 0 ready to switch on, 1 switched on,
2 operation enabled, 3 fault, 4 voltage enabled, 5 quick stop (active low),
6 switch on disabled, 7 warning, 9 remote, 10 target reached, 11 internal
limit active, 12-13 operation mode specific, 14-15 manufacturer specific.
"""

from __future__ import annotations

import enum

from rover_wbc.exceptions import ProtocolError

# Controlword bits (0x6040).
CW_SWITCH_ON = 0x0001
"""Controlword bit 0: switch on."""
CW_ENABLE_VOLTAGE = 0x0002
"""Controlword bit 1: enable voltage."""
CW_QUICK_STOP = 0x0004
"""Controlword bit 2: quick stop (active low: 0 requests a quick stop)."""
CW_ENABLE_OPERATION = 0x0008
"""Controlword bit 3: enable operation."""
CW_FAULT_RESET = 0x0080
"""Controlword bit 7: fault reset, acts on the rising edge."""
CW_HALT = 0x0100
"""Controlword bit 8: halt."""

# Device control commands (CiA 402, Table 27); bits 0-3 and 7.
CMD_SHUTDOWN = 0x0006
"""Transitions 2, 6, 8: to READY_TO_SWITCH_ON."""
CMD_SWITCH_ON = 0x0007
"""Transition 3: READY_TO_SWITCH_ON to SWITCHED_ON (also 5: disable operation)."""
CMD_DISABLE_OPERATION = 0x0007
"""Transition 5: OPERATION_ENABLED to SWITCHED_ON."""
CMD_ENABLE_OPERATION = 0x000F
"""Transitions 4 and 16: to OPERATION_ENABLED."""
CMD_DISABLE_VOLTAGE = 0x0000
"""Transitions 7, 9, 10, 12: to SWITCH_ON_DISABLED."""
CMD_QUICK_STOP = 0x0002
"""Transition 11 from OPERATION_ENABLED to QUICK_STOP_ACTIVE (7, 10 elsewhere)."""
CMD_FAULT_RESET = 0x0080
"""Transition 15 (rising edge of bit 7): FAULT to SWITCH_ON_DISABLED."""

# Statusword bits (0x6041).
SW_READY_TO_SWITCH_ON = 0x0001
"""Statusword bit 0."""
SW_SWITCHED_ON = 0x0002
"""Statusword bit 1."""
SW_OPERATION_ENABLED = 0x0004
"""Statusword bit 2."""
SW_FAULT = 0x0008
"""Statusword bit 3."""
SW_VOLTAGE_ENABLED = 0x0010
"""Statusword bit 4."""
SW_QUICK_STOP = 0x0020
"""Statusword bit 5 (active low: 0 while a quick stop is active)."""
SW_SWITCH_ON_DISABLED = 0x0040
"""Statusword bit 6."""
SW_WARNING = 0x0080
"""Statusword bit 7."""
SW_REMOTE = 0x0200
"""Statusword bit 9."""
SW_TARGET_REACHED = 0x0400
"""Statusword bit 10."""
SW_INTERNAL_LIMIT = 0x0800
"""Statusword bit 11."""


class ModeOfOperation(enum.IntEnum):
    """Modes of operation (objects 0x6060 / 0x6061) used by rover_wbc."""

    CSP = 8
    """Cyclic synchronous position."""
    CSV = 9
    """Cyclic synchronous velocity."""
    CST = 10
    """Cyclic synchronous torque."""


class PowerState(enum.Enum):
    """The eight states of the CiA 402 power state machine."""

    NOT_READY_TO_SWITCH_ON = 'not_ready_to_switch_on'
    SWITCH_ON_DISABLED = 'switch_on_disabled'
    READY_TO_SWITCH_ON = 'ready_to_switch_on'
    SWITCHED_ON = 'switched_on'
    OPERATION_ENABLED = 'operation_enabled'
    QUICK_STOP_ACTIVE = 'quick_stop_active'
    FAULT_REACTION_ACTIVE = 'fault_reaction_active'
    FAULT = 'fault'


# (mask, value, state); CiA 402 Table 30. The order does not matter: the
# patterns are disjoint (checked by the unit tests over all 2**16 words).
_STATUS_PATTERNS = (
    (0x004F, 0x0000, PowerState.NOT_READY_TO_SWITCH_ON),
    (0x004F, 0x0040, PowerState.SWITCH_ON_DISABLED),
    (0x006F, 0x0021, PowerState.READY_TO_SWITCH_ON),
    (0x006F, 0x0023, PowerState.SWITCHED_ON),
    (0x006F, 0x0027, PowerState.OPERATION_ENABLED),
    (0x006F, 0x0007, PowerState.QUICK_STOP_ACTIVE),
    (0x004F, 0x000F, PowerState.FAULT_REACTION_ACTIVE),
    (0x004F, 0x0008, PowerState.FAULT),
)

STATUSWORD_OF = {
    PowerState.NOT_READY_TO_SWITCH_ON: 0x0000,
    PowerState.SWITCH_ON_DISABLED: 0x0040,
    PowerState.READY_TO_SWITCH_ON: 0x0021,
    PowerState.SWITCHED_ON: 0x0023,
    PowerState.OPERATION_ENABLED: 0x0027,
    PowerState.QUICK_STOP_ACTIVE: 0x0007,
    PowerState.FAULT_REACTION_ACTIVE: 0x000F,
    PowerState.FAULT: 0x0008,
}
"""Canonical statusword bits 0-6 of each state (voltage-enabled bit 4 is added by drives)."""


def _check_word(name: str, word) -> int:
    if isinstance(word, bool) or not isinstance(word, int):
        raise ProtocolError(f'{name} must be an int, got {type(word).__name__}')
    if not 0 <= word <= 0xFFFF:
        raise ProtocolError(f'{name} must be a 16-bit unsigned value, got {word:#x}')
    return word


def decode_statusword(statusword: int) -> PowerState:
    """Return the CiA 402 power state that a statusword (0x6041) reports.

    Args:
        statusword: The 16-bit statusword.

    Returns:
        The power state.

    Raises:
        ProtocolError: If ``statusword`` is not a 16-bit unsigned int or its
            bits 0-3, 5 and 6 form no state of CiA 402 Table 30.
    """
    _check_word('statusword', statusword)
    for mask, value, state in _STATUS_PATTERNS:
        if statusword & mask == value:
            return state
    raise ProtocolError(
        f'statusword {statusword:#06x} matches no CiA 402 power state '
        f'(bits 0-6 = {statusword & 0x7F:#04x})'
    )


def is_fault(statusword: int) -> bool:
    """Return True if the statusword reports FAULT or FAULT_REACTION_ACTIVE.

    Raises:
        ProtocolError: As :func:`decode_statusword`.
    """
    return decode_statusword(statusword) in (PowerState.FAULT, PowerState.FAULT_REACTION_ACTIVE)


def controlword_towards_enabled(state: PowerState) -> int:
    """Return the controlword of the next transition from ``state`` towards OPERATION_ENABLED.

    The path is SWITCH_ON_DISABLED → (shutdown, 2) READY_TO_SWITCH_ON →
    (switch on, 3) SWITCHED_ON → (enable operation, 4) OPERATION_ENABLED.
    States the master cannot leave by itself (NOT_READY_TO_SWITCH_ON,
    FAULT_REACTION_ACTIVE) get ``CMD_DISABLE_VOLTAGE`` while the drive
    finishes; QUICK_STOP_ACTIVE gets ``CMD_DISABLE_VOLTAGE`` (transition 12,
    so the drive goes round through SWITCH_ON_DISABLED instead of relying on
    the optional transition 16); FAULT gets ``CMD_DISABLE_VOLTAGE`` because a
    fault reset must be an explicit, edge-triggered decision (see
    :meth:`Cia402Drive.request_fault_reset`).

    Args:
        state: Current power state.

    Returns:
        The 16-bit controlword (bits 0-3 and 7 used).

    Raises:
        ProtocolError: If ``state`` is not a :class:`PowerState`.
    """
    if not isinstance(state, PowerState):
        raise ProtocolError(f'state must be a PowerState, got {state!r}')
    return _TOWARDS_ENABLED[state]


_TOWARDS_ENABLED = {
    PowerState.NOT_READY_TO_SWITCH_ON: CMD_DISABLE_VOLTAGE,
    PowerState.SWITCH_ON_DISABLED: CMD_SHUTDOWN,
    PowerState.READY_TO_SWITCH_ON: CMD_SWITCH_ON,
    PowerState.SWITCHED_ON: CMD_ENABLE_OPERATION,
    PowerState.OPERATION_ENABLED: CMD_ENABLE_OPERATION,
    PowerState.QUICK_STOP_ACTIVE: CMD_DISABLE_VOLTAGE,
    PowerState.FAULT_REACTION_ACTIVE: CMD_DISABLE_VOLTAGE,
    PowerState.FAULT: CMD_DISABLE_VOLTAGE,
}


def controlword_towards_disabled(state: PowerState) -> int:
    """Return the controlword that takes ``state`` to SWITCH_ON_DISABLED (power stage off).

    Raises:
        ProtocolError: If ``state`` is not a :class:`PowerState`.
    """
    if not isinstance(state, PowerState):
        raise ProtocolError(f'state must be a PowerState, got {state!r}')
    return CMD_DISABLE_VOLTAGE


def controlword_quick_stop(state: PowerState) -> int:
    """Return the controlword that requests a CiA 402 quick stop from ``state``.

    From OPERATION_ENABLED this is transition 11 (to QUICK_STOP_ACTIVE; the
    drive decelerates with its quick-stop ramp, then acts on its quick-stop
    option code 0x605A). In QUICK_STOP_ACTIVE it keeps the drive there. From
    READY_TO_SWITCH_ON and SWITCHED_ON it is transitions 7 and 10 (to
    SWITCH_ON_DISABLED). Elsewhere it is harmless.

    Raises:
        ProtocolError: If ``state`` is not a :class:`PowerState`.
    """
    if not isinstance(state, PowerState):
        raise ProtocolError(f'state must be a PowerState, got {state!r}')
    return CMD_QUICK_STOP


class Cia402Drive:
    """Master-side bookkeeping of one CiA 402 drive's power state machine.

    Call :meth:`step` once per bus cycle with the statusword just received; it
    returns the controlword to send in the next cycle. What it aims for is
    set with :meth:`request_enable`, :meth:`request_disable` and
    :meth:`request_quick_stop`; a fault is only left after
    :meth:`request_fault_reset`, which the helper turns into a controlword
    bit 7 rising edge (one cycle low, then high until the drive leaves FAULT).

    Attributes:
        name: Device name used in messages (the joint name on rover_wbc).
        state: Last decoded power state (None before the first statusword).
        statusword: Last statusword received (None before the first).
        controlword: Last controlword returned by :meth:`step`.
    """

    _ENABLE = 'enable'
    _DISABLE = 'disable'
    _QUICK_STOP = 'quick_stop'

    def __init__(self, name: str) -> None:
        """Start with no state known, aiming for SWITCH_ON_DISABLED (power stage off)."""
        if not isinstance(name, str) or not name:
            raise ProtocolError(f'drive name must be a non-empty str, got {name!r}')
        self.name = name
        self.state: PowerState | None = None
        self.statusword: int | None = None
        self.controlword = CMD_DISABLE_VOLTAGE
        self._goal = self._DISABLE
        self._reset_pending = False

    @property
    def goal(self) -> str:
        """What the helper is steering the drive towards: 'enable', 'disable' or 'quick_stop'."""
        return self._goal

    @property
    def enabled(self) -> bool:
        """True if the last statusword reported OPERATION_ENABLED."""
        return self.state is PowerState.OPERATION_ENABLED

    @property
    def faulted(self) -> bool:
        """True if the last statusword reported FAULT or FAULT_REACTION_ACTIVE."""
        return self.state in (PowerState.FAULT, PowerState.FAULT_REACTION_ACTIVE)

    @property
    def fault_reset_pending(self) -> bool:
        """True while a requested fault reset has not yet taken the drive out of FAULT."""
        return self._reset_pending

    def request_enable(self) -> None:
        """Aim for OPERATION_ENABLED (does not reset a fault)."""
        self._goal = self._ENABLE

    def request_disable(self) -> None:
        """Aim for SWITCH_ON_DISABLED (power stage off)."""
        self._goal = self._DISABLE

    def request_quick_stop(self) -> None:
        """Aim for QUICK_STOP_ACTIVE (the drive's own quick-stop reaction)."""
        self._goal = self._QUICK_STOP

    def request_fault_reset(self) -> None:
        """Reset the fault on the next cycles by a rising edge of controlword bit 7.

        Has no effect unless the drive is (or becomes) in FAULT; the request is
        dropped once the drive has left FAULT.
        """
        self._reset_pending = True

    def step(self, statusword: int) -> int:
        """Digest one statusword and return the controlword for the next cycle.

        Args:
            statusword: 16-bit statusword received this cycle.

        Returns:
            The 16-bit controlword to send.

        Raises:
            ProtocolError: If the statusword is not a valid CiA 402 state.
        """
        state = decode_statusword(statusword)
        self.state = state
        self.statusword = statusword
        if state is PowerState.FAULT:
            if self._reset_pending and not self.controlword & CW_FAULT_RESET:
                cw = CMD_FAULT_RESET  # previous word had bit 7 low: this is the rising edge
            elif self._reset_pending:
                cw = CMD_DISABLE_VOLTAGE  # drop bit 7 so that the next edge can rise
            else:
                cw = CMD_DISABLE_VOLTAGE
        else:
            if state is not PowerState.FAULT_REACTION_ACTIVE:
                self._reset_pending = False
            if self._goal == self._ENABLE:
                cw = controlword_towards_enabled(state)
            elif self._goal == self._QUICK_STOP:
                cw = controlword_quick_stop(state)
            else:
                cw = controlword_towards_disabled(state)
        self.controlword = cw
        return cw
