"""Bus-load arithmetic of the arm's CAN buses, and the refusal of what a bus cannot carry.

Frame lengths are worst case (maximum bit stuffing), standard 11-bit
identifiers:

* classic CAN, ``n`` data bytes: ``47 + 8 n`` bits of frame (SOF, identifier,
  RTR, IDE, r0, DLC, data, CRC, CRC delimiter, ACK, EOF, intermission) plus
  at most ``floor((34 + 8 n - 1) / 4)`` stuff bits in the ``34 + 8 n`` bits
  from SOF to the end of the CRC: 135 bits for 8 bytes, 55 bits for a SYNC.
* CAN FD (bit-rate switch), ``n`` data bytes: 17 arbitration bits (SOF to
  BRS) with up to 4 stuff bits and 13 tail bits (CRC delimiter, ACK, EOF,
  intermission) at the nominal bit rate; ESI, DLC, data, stuff count and CRC
  (17 bits up to 16 bytes, 21 above) with up to ``floor((5 + 8 n - 1) / 4)``
  dynamic and ``ceil(crc_bits / 4)`` fixed stuff bits at the data bit rate.

Load = time on the wire per second; a bus is accepted up to a limit (70 %
by default) that leaves room for SDO, EMCY and retransmissions.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

from rover_wbc.exceptions import ConfigError
from rover_wbc.hardware.can_arm import protocol as p


def classic_frame_bits(data_bytes: int) -> int:
    """Return the worst-case length of a classic CAN frame with standard identifier, bits.

    Args:
        data_bytes: Payload, 0..8 bytes.

    Raises:
        ConfigError: If ``data_bytes`` is outside 0..8.
    """
    if not 0 <= data_bytes <= 8:
        raise ConfigError(f'a classic CAN frame holds 0..8 data bytes, got {data_bytes}')
    stuffable = 34 + 8 * data_bytes
    return 47 + 8 * data_bytes + (stuffable - 1) // 4


_FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)


def fd_frame_time_s(data_bytes: int, nominal_bitrate: float, data_bitrate: float) -> float:
    """Return the worst-case duration of a CAN FD frame with bit-rate switch, s.

    Args:
        data_bytes: Payload, rounded up to the next valid FD length (<= 64).
        nominal_bitrate: Arbitration bit rate, bit/s.
        data_bitrate: Data-phase bit rate, bit/s.

    Raises:
        ConfigError: If ``data_bytes`` exceeds 64.
    """
    if not 0 <= data_bytes <= 64:
        raise ConfigError(f'a CAN FD frame holds 0..64 data bytes, got {data_bytes}')
    n = next(length for length in _FD_LENGTHS if length >= data_bytes)
    crc_bits = 17 if n <= 16 else 21
    nominal_bits = 17 + 4 + 13
    data_bits = 1 + 4 + 8 * n + 4 + crc_bits
    data_bits += (5 + 8 * n - 1) // 4 + math.ceil(crc_bits / 4)
    return nominal_bits / nominal_bitrate + data_bits / data_bitrate


SYNC_BITS = classic_frame_bits(p.SYNC_PAYLOAD_BYTES)
"""Worst-case SYNC frame length, bits (55)."""
HEARTBEAT_BITS = classic_frame_bits(p.HEARTBEAT_PAYLOAD_BYTES)
"""Worst-case heartbeat frame length, bits (65)."""
JOINT_CYCLE_BITS = sum(classic_frame_bits(n) for n in p.PDO_PAYLOAD_BYTES.values())
"""Worst-case bits per joint per arm cycle: RPDO1 + TPDO1 + TPDO2 (95 + 115 + 115)."""


@dataclass(frozen=True)
class BusLoad:
    """Worst-case load of one classic CAN bus of the arm.

    Attributes:
        channel: Bus channel name.
        bitrate: Nominal bit rate, bit/s.
        joints: Number of arm drives on the bus.
        arm_rate_hz: Arm cycle rate (SYNC rate), Hz.
        cycle_bits: Bits per arm cycle (the drives' PDOs plus one SYNC).
        heartbeat_bits_per_s: Heartbeat traffic (drives and master), bit/s.
        load: Fraction of the bus time used (1.0 = 100 %).
        limit: Accepted fraction.
        max_rate_hz: Highest arm rate at which ``load`` stays within ``limit``, Hz.
    """

    channel: str
    bitrate: int
    joints: int
    arm_rate_hz: float
    cycle_bits: int
    heartbeat_bits_per_s: float
    load: float
    limit: float
    max_rate_hz: float

    @property
    def fits(self) -> bool:
        """True if the load is within the limit."""
        return self.load <= self.limit

    def arithmetic(self) -> str:
        """Return the load computation as one line of text."""
        return (
            f'{self.channel}: {self.joints} joints x {JOINT_CYCLE_BITS} bits (RPDO1 '
            f'{classic_frame_bits(p.PDO_PAYLOAD_BYTES["rpdo1"])} + TPDO1 '
            f'{classic_frame_bits(p.PDO_PAYLOAD_BYTES["tpdo1"])} + TPDO2 '
            f'{classic_frame_bits(p.PDO_PAYLOAD_BYTES["tpdo2"])}) + SYNC {SYNC_BITS} = '
            f'{self.cycle_bits} bits/cycle x {self.arm_rate_hz:g} Hz + heartbeats '
            f'{self.heartbeat_bits_per_s:.0f} bit/s = '
            f'{self.cycle_bits * self.arm_rate_hz + self.heartbeat_bits_per_s:.0f} bit/s '
            f'on {self.bitrate} bit/s = {100.0 * self.load:.1f} % '
            f'(limit {100.0 * self.limit:.0f} %, max arm rate {self.max_rate_hz:.0f} Hz)'
        )


def cyclic_load(frame_bits_per_cycle: int, rate_hz: float, bitrate: float,
                extra_bits_per_s: float = 0.0) -> float:
    """Return the bus load of a periodic set of frames, as a fraction.

    Args:
        frame_bits_per_cycle: Bits on the wire per cycle.
        rate_hz: Cycle rate, Hz.
        bitrate: Bus bit rate, bit/s.
        extra_bits_per_s: Other periodic traffic (heartbeats), bit/s.
    """
    return (frame_bits_per_cycle * rate_hz + extra_bits_per_s) / bitrate


def max_rate_hz(frame_bits_per_cycle: int, bitrate: float, limit: float,
                extra_bits_per_s: float = 0.0) -> float:
    """Return the highest cycle rate at which the load stays within ``limit``, Hz."""
    return max(0.0, (limit * bitrate - extra_bits_per_s) / frame_bits_per_cycle)


def bus_load(channel: str, bitrate: int, joints: int, arm_rate_hz: float,
             heartbeat_period_s: float, master_heartbeat_period_s: float,
             limit: float) -> BusLoad:
    """Compute the worst-case load of one arm bus with this module's PDO layout.

    Args:
        channel: Bus channel name (for messages).
        bitrate: Nominal bit rate, bit/s.
        joints: Number of drives on the bus.
        arm_rate_hz: Arm cycle rate, Hz.
        heartbeat_period_s: Drives' heartbeat period, s.
        master_heartbeat_period_s: Master's heartbeat period, s.
        limit: Accepted load fraction.
    """
    cycle_bits = joints * JOINT_CYCLE_BITS + SYNC_BITS
    heartbeat = HEARTBEAT_BITS * (joints / heartbeat_period_s + 1.0 / master_heartbeat_period_s)
    return BusLoad(
        channel=channel, bitrate=bitrate, joints=joints, arm_rate_hz=arm_rate_hz,
        cycle_bits=cycle_bits, heartbeat_bits_per_s=heartbeat,
        load=cyclic_load(cycle_bits, arm_rate_hz, bitrate, heartbeat), limit=limit,
        max_rate_hz=max_rate_hz(cycle_bits, bitrate, limit, heartbeat),
    )


def fd_cycle_time_s(frame_bytes: list[int], nominal_bitrate: float = 1e6,
                    data_bitrate: float = 5e6) -> float:
    """Return the worst-case time of one arm cycle on a CAN FD bus, s.

    Args:
        frame_bytes: Payload of each FD frame of the cycle (the SYNC, a classic
            frame, is added).
        nominal_bitrate: Arbitration bit rate, bit/s.
        data_bitrate: Data-phase bit rate, bit/s.
    """
    return (sum(fd_frame_time_s(n, nominal_bitrate, data_bitrate) for n in frame_bytes)
            + SYNC_BITS / nominal_bitrate)


def _alternatives(loads: list[BusLoad], total_joints: int, arm_rate_hz: float,
                  heartbeat_period_s: float, master_heartbeat_period_s: float,
                  limit: float) -> list[str]:
    bitrate = max(load.bitrate for load in loads)
    worst = min(loads, key=lambda load: load.max_rate_hz)
    lines = [f'a lower arm rate: at most {worst.max_rate_hz:.0f} Hz with this bus layout '
             f'(bus {worst.channel} reaches the {100 * limit:.0f} % limit)']
    seen = {math.ceil(total_joints / len(loads))}
    for n_buses in range(len(loads) + 1, total_joints + 1):
        per_bus = math.ceil(total_joints / n_buses)
        if per_bus in seen:
            continue
        seen.add(per_bus)
        load = bus_load('bus', bitrate, per_bus, arm_rate_hz, heartbeat_period_s,
                        master_heartbeat_period_s, limit)
        text = (f'{n_buses} classic {bitrate} bit/s buses of at most {per_bus} joints: '
                f'{100 * load.load:.1f} % each at {arm_rate_hz:g} Hz')
        if load.fits:
            lines.append(text)
            break
        lines.append(f'{text} (fits up to {load.max_rate_hz:.0f} Hz)')
    rpdo, tpdo1, tpdo2 = (p.PDO_PAYLOAD_BYTES[k] for k in ('rpdo1', 'tpdo1', 'tpdo2'))
    fd_options = (
        (f'{total_joints} x ({rpdo}-byte RPDO + one {tpdo1 + tpdo2}-byte TPDO)',
         [rpdo, tpdo1 + tpdo2] * total_joints),
        (f'one {rpdo * total_joints}-byte command frame for all drives + {total_joints} x '
         f'{tpdo1 + tpdo2}-byte TPDO', [rpdo * total_joints]
         + [tpdo1 + tpdo2] * total_joints),
    )
    for text, frames in fd_options:
        cycle_s = fd_cycle_time_s(frames)
        lines.append(f'CAN FD 1/5 Mbit/s, {text} + SYNC: {100 * cycle_s * arm_rate_hz:.1f} % '
                     f'(fits up to {limit / cycle_s:.0f} Hz; needs CANopen FD drives, this '
                     f'backend builds classic frames only)')
    return lines


def check_bus_loads(layout: list[tuple[str, int, int]], arm_rate_hz: float,
                    heartbeat_period_s: float, master_heartbeat_period_s: float,
                    limit: float) -> list[BusLoad]:
    """Compute the load of every bus and refuse a layout that does not fit.

    Args:
        layout: One ``(channel, bitrate, joints)`` per bus.
        arm_rate_hz: Arm cycle rate, Hz.
        heartbeat_period_s: Drives' heartbeat period, s.
        master_heartbeat_period_s: Master's heartbeat period, s.
        limit: Accepted load fraction (0, 1].

    Returns:
        The :class:`BusLoad` of each bus, in layout order.

    Raises:
        ConfigError: If a bus exceeds ``limit``; the message holds the
            arithmetic of every bus and what would fit instead (a lower arm
            rate, more buses, CAN FD).
    """
    loads = [bus_load(channel, bitrate, joints, arm_rate_hz, heartbeat_period_s,
                      master_heartbeat_period_s, limit)
             for channel, bitrate, joints in layout]
    if all(load.fits for load in loads):
        return loads
    total = sum(load.joints for load in loads)
    alternatives = _alternatives(loads, total, arm_rate_hz, heartbeat_period_s,
                                 master_heartbeat_period_s, limit)
    raise ConfigError(
        'arm bus load exceeds the limit: ' + '; '.join(load.arithmetic() for load in loads)
        + '. What fits instead: ' + '; '.join(alternatives) + '.'
    )
