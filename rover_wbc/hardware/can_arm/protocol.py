"""The CANopen protocol of the arm bus: identifiers, PDO layout, scaling, object dictionary.

Each Jaco2 joint is one CANopen CiA 402 drive (node id 1..127) in cyclic
synchronous torque mode (CST, 0x6060 = 10). Per arm cycle the master sends,
on each bus, one RPDO per drive and then one SYNC; each drive applies the
RPDO it received before the SYNC and answers the SYNC with two TPDOs sampled
at the SYNC (transmission type 1, synchronous every SYNC):

========  ==========  =====================================================  =====
PDO       COB-ID      mapping (little endian)                                bytes
========  ==========  =====================================================  =====
RPDO1     0x200 + id  controlword 0x6040 (u16), target torque 0x6071 (i16)   4
TPDO1     0x180 + id  statusword 0x6041 (u16), position actual 0x6064 (i32)  6
TPDO2     0x280 + id  velocity actual 0x606C (i32), torque actual 0x6077     6
                      (i16)
SYNC      0x080       no data                                                0
========  ==========  =====================================================  =====

One 8-byte classic frame cannot hold statusword, position, velocity and
torque (12 bytes), hence two TPDOs. Every drive produces a heartbeat
(0x700 + id, period 0x1017) that the master watches; the master produces its
own heartbeat (0x700 + master id) that each drive consumes (0x1016) with an
abort-connection reaction (0x6007 = 3, quick stop).

Scaling: torques in per-mille of the drive's rated torque 0x6076 (mNm),
positions in encoder counts at the joint output (``counts_per_rev`` counts
per revolution, so rad = counts * 2 pi / counts_per_rev), velocities in
counts per second with the same factor (the factor groups 0x6091/0x6092 are
assumed to be 1).
"""

from __future__ import annotations

import math
import struct

from canopen import objectdictionary as od
from canopen.objectdictionary import ObjectDictionary, ODRecord, ODVariable

from rover_wbc.hardware.cia402 import ModeOfOperation

SYNC_COB_ID = 0x080
"""COB-ID of the SYNC object (0x1005 default)."""
NMT_COB_ID = 0x000
"""COB-ID of NMT commands."""
EMCY_BASE = 0x080
"""EMCY COB-ID is EMCY_BASE + node id."""
RPDO1_BASE = 0x200
"""RPDO1 (command) COB-ID is RPDO1_BASE + node id."""
TPDO1_BASE = 0x180
"""TPDO1 (statusword, position) COB-ID is TPDO1_BASE + node id."""
TPDO2_BASE = 0x280
"""TPDO2 (velocity, torque) COB-ID is TPDO2_BASE + node id."""
HEARTBEAT_BASE = 0x700
"""Heartbeat / boot-up COB-ID is HEARTBEAT_BASE + node id."""

TRANSMISSION_SYNCHRONOUS = 1
"""PDO transmission type: synchronous, every SYNC (CiA 301)."""
ABORT_CONNECTION_QUICK_STOP = 3
"""0x6007 abort connection option code: quick stop (CiA 402)."""
QUICK_STOP_OPTION_HOLD = 6
"""0x605A quick stop option code: quick-stop ramp, then stay in QUICK STOP ACTIVE."""

DEVICE_TYPE_CIA402_SERVO = 0x00020192
"""0x1000 device type: CiA 402 (0x0192), servo drive (0x0002)."""
SUPPORTED_MODE_CST_BIT = 1 << 9
"""0x6502 supported drive modes: bit 9 is cyclic synchronous torque."""

# Object indices used by the arm bus.
IDX_DEVICE_TYPE = 0x1000
IDX_CYCLE_PERIOD = 0x1006
IDX_CONSUMER_HEARTBEAT = 0x1016
IDX_PRODUCER_HEARTBEAT = 0x1017
IDX_ABORT_CONNECTION = 0x6007
IDX_CONTROLWORD = 0x6040
IDX_STATUSWORD = 0x6041
IDX_QUICK_STOP_OPTION = 0x605A
IDX_MODES_OF_OPERATION = 0x6060
IDX_MODES_DISPLAY = 0x6061
IDX_POSITION_ACTUAL = 0x6064
IDX_VELOCITY_ACTUAL = 0x606C
IDX_TARGET_TORQUE = 0x6071
IDX_MAX_TORQUE = 0x6072
IDX_RATED_TORQUE = 0x6076
IDX_TORQUE_ACTUAL = 0x6077
IDX_SUPPORTED_MODES = 0x6502

RPDO1_MAPPING = ((IDX_CONTROLWORD, 0, 16), (IDX_TARGET_TORQUE, 0, 16))
"""RPDO1 mapping as (index, subindex, bits)."""
TPDO1_MAPPING = ((IDX_STATUSWORD, 0, 16), (IDX_POSITION_ACTUAL, 0, 32))
"""TPDO1 mapping as (index, subindex, bits)."""
TPDO2_MAPPING = ((IDX_VELOCITY_ACTUAL, 0, 32), (IDX_TORQUE_ACTUAL, 0, 16))
"""TPDO2 mapping as (index, subindex, bits)."""

RPDO1_STRUCT = struct.Struct('<Hh')
"""Codec of RPDO1: controlword (u16), target torque (i16, per-mille)."""
TPDO1_STRUCT = struct.Struct('<Hi')
"""Codec of TPDO1: statusword (u16), position actual (i32, counts)."""
TPDO2_STRUCT = struct.Struct('<ih')
"""Codec of TPDO2: velocity actual (i32, counts/s), torque actual (i16, per-mille)."""

PDO_PAYLOAD_BYTES = {
    'rpdo1': RPDO1_STRUCT.size,
    'tpdo1': TPDO1_STRUCT.size,
    'tpdo2': TPDO2_STRUCT.size,
}
"""Data bytes of each cyclic PDO (used by the bus-load arithmetic)."""
HEARTBEAT_PAYLOAD_BYTES = 1
"""Data bytes of a heartbeat frame (the NMT state)."""
SYNC_PAYLOAD_BYTES = 0
"""Data bytes of a SYNC frame (no counter)."""

INT16_MAX = 32767
"""Largest per-mille value a 16-bit torque object holds."""

NMT_STATE_NAMES = {
    0: 'INITIALISING',
    4: 'STOPPED',
    5: 'OPERATIONAL',
    127: 'PRE-OPERATIONAL',
}
"""Heartbeat state byte (bit 7 masked) to NMT state name (CiA 301)."""
NMT_OPERATIONAL = 5
"""Heartbeat state byte of OPERATIONAL."""


def torque_to_permille(torque_nm: float, rated_torque_nm: float) -> int:
    """Convert a torque in Nm to the per-mille-of-rated integer of 0x6071.

    Args:
        torque_nm: Torque, Nm (finite, already within the limits).
        rated_torque_nm: The drive's rated torque 0x6076, Nm (> 0).

    Returns:
        The rounded per-mille value, clamped to the int16 range.
    """
    value = round(torque_nm / rated_torque_nm * 1000.0)
    return max(-INT16_MAX, min(INT16_MAX, value))


def permille_to_torque(permille: int, rated_torque_nm: float) -> float:
    """Convert a per-mille-of-rated value (0x6071 / 0x6077) to Nm."""
    return permille * rated_torque_nm / 1000.0


def counts_to_rad(counts: int, counts_per_rev: int) -> float:
    """Convert encoder counts (or counts/s) at the joint output to rad (or rad/s)."""
    return counts * (2.0 * math.pi / counts_per_rev)


def rad_to_counts(angle_rad: float, counts_per_rev: int) -> int:
    """Convert rad (or rad/s) to the nearest encoder count (or counts/s)."""
    return round(angle_rad * counts_per_rev / (2.0 * math.pi))


def consumer_heartbeat_entry(producer_node_id: int, timeout_ms: int) -> int:
    """Return the 0x1016 sub-entry: producer node id in bits 16-23, time in ms in bits 0-15."""
    return (producer_node_id & 0xFF) << 16 | (timeout_ms & 0xFFFF)


def _var(name: str, index: int, subindex: int, data_type: int, access: str,
         default: int | None = None) -> ODVariable:
    var = ODVariable(name, index, subindex)
    var.data_type = data_type
    var.access_type = access
    if default is not None:
        var.default = default
    return var


def _add_pdo_parameters(dictionary: ObjectDictionary, node_id: int) -> None:
    """Add RPDO/TPDO 1..4 communication and mapping records (disabled by default)."""
    for com_base, map_base, cob_base, kind in ((0x1400, 0x1600, 0x200, 'RPDO'),
                                               (0x1800, 0x1A00, 0x180, 'TPDO')):
        for k in range(4):
            com = ODRecord(f'{kind}{k + 1} communication parameter', com_base + k)
            com.add_member(_var('Highest sub-index', com_base + k, 0, od.UNSIGNED8, 'const', 5))
            cob_id = (cob_base + 0x100 * k + node_id) | (1 << 31)
            com.add_member(_var('COB-ID', com_base + k, 1, od.UNSIGNED32, 'rw', cob_id))
            com.add_member(_var('Transmission type', com_base + k, 2, od.UNSIGNED8, 'rw', 255))
            com.add_member(_var('Inhibit time', com_base + k, 3, od.UNSIGNED16, 'rw', 0))
            com.add_member(_var('Event timer', com_base + k, 5, od.UNSIGNED16, 'rw', 0))
            dictionary.add_object(com)
            mapping = ODRecord(f'{kind}{k + 1} mapping parameter', map_base + k)
            mapping.add_member(_var('Number of mapped objects', map_base + k, 0,
                                    od.UNSIGNED8, 'rw', 0))
            for sub in range(1, 9):
                mapping.add_member(_var(f'Mapped object {sub}', map_base + k, sub,
                                        od.UNSIGNED32, 'rw', 0))
            dictionary.add_object(mapping)


def build_object_dictionary(node_id: int, rated_torque_nm: float,
                            supported_modes: int = SUPPORTED_MODE_CST_BIT) -> ObjectDictionary:
    """Build the object dictionary of one arm drive in code (no EDS file ships).

    The same dictionary serves the master (type information for SDO access and
    PDO mapping) and the emulated drive of the tests (default values).

    Args:
        node_id: CANopen node id, 1..127.
        rated_torque_nm: Rated torque stored as the default of 0x6076, Nm.
        supported_modes: Default of 0x6502 supported drive modes (bit 9: CST).

    Returns:
        A new :class:`canopen.objectdictionary.ObjectDictionary`.
    """
    dictionary = ObjectDictionary()
    dictionary.node_id = node_id
    add = dictionary.add_object
    add(_var('Device type', IDX_DEVICE_TYPE, 0, od.UNSIGNED32, 'ro', DEVICE_TYPE_CIA402_SERVO))
    add(_var('Communication cycle period', IDX_CYCLE_PERIOD, 0, od.UNSIGNED32, 'rw', 0))
    consumer = ODRecord('Consumer heartbeat time', IDX_CONSUMER_HEARTBEAT)
    consumer.add_member(_var('Highest sub-index', IDX_CONSUMER_HEARTBEAT, 0,
                             od.UNSIGNED8, 'const', 1))
    consumer.add_member(_var('Consumer heartbeat time 1', IDX_CONSUMER_HEARTBEAT, 1,
                             od.UNSIGNED32, 'rw', 0))
    add(consumer)
    add(_var('Producer heartbeat time', IDX_PRODUCER_HEARTBEAT, 0, od.UNSIGNED16, 'rw', 0))
    _add_pdo_parameters(dictionary, node_id)
    add(_var('Abort connection option code', IDX_ABORT_CONNECTION, 0, od.INTEGER16, 'rw', 1))
    add(_var('Controlword', IDX_CONTROLWORD, 0, od.UNSIGNED16, 'rw', 0))
    add(_var('Statusword', IDX_STATUSWORD, 0, od.UNSIGNED16, 'ro', 0))
    add(_var('Quick stop option code', IDX_QUICK_STOP_OPTION, 0, od.INTEGER16, 'rw', 2))
    add(_var('Modes of operation', IDX_MODES_OF_OPERATION, 0, od.INTEGER8, 'rw', 0))
    add(_var('Modes of operation display', IDX_MODES_DISPLAY, 0, od.INTEGER8, 'ro', 0))
    add(_var('Position actual value', IDX_POSITION_ACTUAL, 0, od.INTEGER32, 'ro', 0))
    add(_var('Velocity actual value', IDX_VELOCITY_ACTUAL, 0, od.INTEGER32, 'ro', 0))
    add(_var('Target torque', IDX_TARGET_TORQUE, 0, od.INTEGER16, 'rw', 0))
    add(_var('Max torque', IDX_MAX_TORQUE, 0, od.UNSIGNED16, 'rw', 1000))
    add(_var('Motor rated torque', IDX_RATED_TORQUE, 0, od.UNSIGNED32, 'rw',
             round(rated_torque_nm * 1000.0)))
    add(_var('Torque actual value', IDX_TORQUE_ACTUAL, 0, od.INTEGER16, 'ro', 0))
    add(_var('Supported drive modes', IDX_SUPPORTED_MODES, 0, od.UNSIGNED32, 'ro',
             supported_modes))
    return dictionary


CST = int(ModeOfOperation.CST)
"""Modes of operation value of cyclic synchronous torque (10)."""
