"""Exhaustive tests of the bus-independent CiA 402 helpers (rover_wbc.hardware.cia402)."""

from __future__ import annotations

import pytest

from rover_wbc.exceptions import ProtocolError
from rover_wbc.hardware import cia402
from rover_wbc.hardware.cia402 import Cia402Drive, PowerState

# CiA 402 Table 30, written out bit by bit (x = don't care), bits 6..0.
TABLE_30 = {
    PowerState.NOT_READY_TO_SWITCH_ON: '0xx0000',
    PowerState.SWITCH_ON_DISABLED: '1xx0000',
    PowerState.READY_TO_SWITCH_ON: '01x0001',
    PowerState.SWITCHED_ON: '01x0011',
    PowerState.OPERATION_ENABLED: '01x0111',
    PowerState.QUICK_STOP_ACTIVE: '00x0111',
    PowerState.FAULT_REACTION_ACTIVE: '0xx1111',
    PowerState.FAULT: '0xx1000',
}


def _matches(word: int, pattern: str) -> bool:
    for bit, ch in zip(range(6, -1, -1), pattern, strict=True):
        if ch != 'x' and ((word >> bit) & 1) != int(ch):
            return False
    return True


def test_decode_every_statusword_against_table_30():
    counts = dict.fromkeys(PowerState, 0)
    for word in range(0x10000):
        expected = [s for s, p in TABLE_30.items() if _matches(word, p)]
        assert len(expected) <= 1
        if expected:
            assert cia402.decode_statusword(word) is expected[0]
            counts[expected[0]] += 1
        else:
            with pytest.raises(ProtocolError, match='matches no CiA 402 power state'):
                cia402.decode_statusword(word)
    assert all(n > 0 for n in counts.values())


@pytest.mark.parametrize('bad', [-1, 0x10000, 1.0, '0x27', None, True])
def test_decode_rejects_non_words(bad):
    with pytest.raises(ProtocolError):
        cia402.decode_statusword(bad)


def test_canonical_statuswords_decode_to_their_state():
    for state, word in cia402.STATUSWORD_OF.items():
        assert cia402.decode_statusword(word) is state
        assert cia402.decode_statusword(word | 0x0010 | 0x0200 | 0x0400) is state


def test_is_fault():
    assert cia402.is_fault(0x0008)
    assert cia402.is_fault(0x000F)
    assert not cia402.is_fault(0x0027)


@pytest.mark.parametrize('state,cw', [
    (PowerState.NOT_READY_TO_SWITCH_ON, 0x0000),
    (PowerState.SWITCH_ON_DISABLED, 0x0006),
    (PowerState.READY_TO_SWITCH_ON, 0x0007),
    (PowerState.SWITCHED_ON, 0x000F),
    (PowerState.OPERATION_ENABLED, 0x000F),
    (PowerState.QUICK_STOP_ACTIVE, 0x0000),
    (PowerState.FAULT_REACTION_ACTIVE, 0x0000),
    (PowerState.FAULT, 0x0000),
])
def test_controlword_towards_enabled(state, cw):
    assert cia402.controlword_towards_enabled(state) == cw
    assert not cia402.controlword_towards_enabled(state) & cia402.CW_FAULT_RESET


def test_controlword_functions_reject_non_states():
    for f in (cia402.controlword_towards_enabled, cia402.controlword_towards_disabled,
              cia402.controlword_quick_stop):
        with pytest.raises(ProtocolError):
            f('operation_enabled')


def test_modes_of_operation_values():
    assert (cia402.ModeOfOperation.CSP, cia402.ModeOfOperation.CSV,
            cia402.ModeOfOperation.CST) == (8, 9, 10)


def _device(state: PowerState, cw: int, prev_cw: int) -> PowerState:
    """Return the next device state (reference reading of CiA 402 Fig. 30 / Table 27)."""
    if state is PowerState.FAULT:
        return PowerState.SWITCH_ON_DISABLED if cw & 0x80 and not prev_cw & 0x80 else state
    if state is PowerState.NOT_READY_TO_SWITCH_ON:
        return PowerState.SWITCH_ON_DISABLED
    if state is PowerState.FAULT_REACTION_ACTIVE:
        return PowerState.FAULT
    c = cw & 0x0F
    table = {
        PowerState.SWITCH_ON_DISABLED: {0x6: PowerState.READY_TO_SWITCH_ON,
                                        0xE: PowerState.READY_TO_SWITCH_ON},
        PowerState.READY_TO_SWITCH_ON: {0x7: PowerState.SWITCHED_ON,
                                        0xF: PowerState.SWITCHED_ON},
        PowerState.SWITCHED_ON: {0xF: PowerState.OPERATION_ENABLED,
                                 0x6: PowerState.READY_TO_SWITCH_ON,
                                 0xE: PowerState.READY_TO_SWITCH_ON},
        PowerState.OPERATION_ENABLED: {0x7: PowerState.SWITCHED_ON,
                                       0x6: PowerState.READY_TO_SWITCH_ON,
                                       0xE: PowerState.READY_TO_SWITCH_ON,
                                       0x2: PowerState.QUICK_STOP_ACTIVE,
                                       0xA: PowerState.QUICK_STOP_ACTIVE},
        PowerState.QUICK_STOP_ACTIVE: {0xF: PowerState.OPERATION_ENABLED},
    }
    if not c & 0x2:
        return PowerState.SWITCH_ON_DISABLED
    if c & 0x6 == 0x2 and state in (PowerState.READY_TO_SWITCH_ON, PowerState.SWITCHED_ON):
        return PowerState.SWITCH_ON_DISABLED
    return table[state].get(c, state)


@pytest.mark.parametrize('start', list(PowerState))
def test_helper_reaches_operation_enabled_from_every_state(start):
    drive = Cia402Drive('steer_fl')
    drive.request_enable()
    drive.request_fault_reset()
    state, prev_cw = start, 0
    for _ in range(12):
        cw = drive.step(cia402.STATUSWORD_OF[state])
        state, prev_cw = _device(state, cw, prev_cw), cw
    assert state is PowerState.OPERATION_ENABLED
    assert drive.step(cia402.STATUSWORD_OF[state]) == cia402.CMD_ENABLE_OPERATION
    assert drive.enabled and not drive.faulted and not drive.fault_reset_pending


def test_fault_is_not_left_without_an_explicit_reset():
    drive = Cia402Drive('drive_fl')
    drive.request_enable()
    for _ in range(20):
        cw = drive.step(cia402.STATUSWORD_OF[PowerState.FAULT])
        assert not cw & cia402.CW_FAULT_RESET
    assert drive.faulted


def test_fault_reset_is_a_rising_edge_and_repeats_while_the_fault_persists():
    drive = Cia402Drive('drive_fl')
    drive.controlword = cia402.CMD_FAULT_RESET   # bit 7 high before: no edge possible yet
    drive.request_fault_reset()
    words = [drive.step(cia402.STATUSWORD_OF[PowerState.FAULT]) for _ in range(6)]
    assert words == [0x0000, 0x0080, 0x0000, 0x0080, 0x0000, 0x0080]
    drive.step(cia402.STATUSWORD_OF[PowerState.SWITCH_ON_DISABLED])
    assert not drive.fault_reset_pending


def test_quick_stop_and_disable_goals():
    drive = Cia402Drive('drive_rr')
    drive.request_enable()
    assert drive.step(0x0027) == cia402.CMD_ENABLE_OPERATION
    drive.request_quick_stop()
    assert drive.goal == 'quick_stop'
    assert drive.step(0x0027) == cia402.CMD_QUICK_STOP
    assert _device(PowerState.OPERATION_ENABLED, cia402.CMD_QUICK_STOP, 0xF) is \
        PowerState.QUICK_STOP_ACTIVE
    drive.request_disable()
    assert drive.step(0x0007) == cia402.CMD_DISABLE_VOLTAGE


def test_helper_rejects_bad_names_and_words():
    with pytest.raises(ProtocolError):
        Cia402Drive('')
    drive = Cia402Drive('steer_rl')
    with pytest.raises(ProtocolError):
        drive.step(0x0001)   # bits 0..6 = 0000001: no state
