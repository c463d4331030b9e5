"""Configuration of the arm's CAN buses: :class:`ArmBusConfig` and its YAML loader.

The YAML file (``config/arm_can.yaml``) holds one mapping ``arm_can``::

    arm_can:
      interface: socketcan          # python-can interface name
      arm_rate_hz: 100.0            # SYNC / command rate; commands are down-sampled to it
      bus_load_limit: 0.70          # refuse buses loaded above this fraction
      heartbeat_period_s: 0.010     # drives' heartbeat, written to 0x1017
      heartbeat_timeout_s: 0.030    # master's heartbeat consumer watchdog
      master_node_id: 127           # the master's own heartbeat 0x700 + 127
      master_heartbeat_period_s: 0.010
      drive_heartbeat_timeout_s: 0.050   # drives' consumer time for the master (0x1016)
      watchdog_period_s: 0.002      # how often the cycle thread checks heartbeats
      enable_timeout_s: 1.0         # NMT start and CiA 402 enable must finish in this time
      sdo_timeout_s: 0.3
      buses:
        - {channel: can0, bitrate: 1000000, joints: [j2n6s300_joint_1, ...]}
      joints:
        j2n6s300_joint_1: {node_id: 1, torque_limit_nm: 30.5, rated_torque_nm: 12.0,
                           counts_per_rev: 1048576}

Every check happens in the constructor, the bus-load check included, so an
:class:`ArmBusConfig` that exists is one the buses can carry.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
import math
from pathlib import Path

import yaml

from rover_wbc.exceptions import ConfigError
from rover_wbc.hardware.can_arm import protocol as p
from rover_wbc.hardware.can_arm.bus_load import BusLoad, check_bus_loads
from rover_wbc.names import ARM_JOINTS

JACO2_PEAK_TORQUE_NM = dict(zip(ARM_JOINTS, (30.5, 30.5, 30.5, 6.8, 6.8, 6.8), strict=True))
"""Peak torque of the Jaco2 actuators (K-75+ for joints 1-3, K-58 for 4-6), Nm."""

CLASSIC_BITRATES = (10_000, 20_000, 50_000, 125_000, 250_000, 500_000, 800_000, 1_000_000)
"""CiA 301 bit rates a classic CANopen bus may use, bit/s."""

MAX_ARM_RATE_HZ = 1000.0
"""Highest arm rate accepted (the 1 ms SYNC period of fast CANopen systems), Hz."""


def _positive(name: str, value, upper: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f'{name} must be a number, got {value!r}')
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ConfigError(f'{name} must be finite and > 0, got {value!r}')
    if upper is not None and value > upper:
        raise ConfigError(f'{name} must be <= {upper:g}, got {value:g}')
    return value


def _whole_ms(name: str, value: float, upper_ms: int = 0xFFFF) -> int:
    ms = round(value * 1000.0)
    if abs(ms - value * 1000.0) > 1e-6 or not 1 <= ms <= upper_ms:
        raise ConfigError(f'{name} must be a whole number of milliseconds in 1..{upper_ms} ms '
                          f'(CANopen stores it in ms), got {value!r} s')
    return ms


def _node_id(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 127:
        raise ConfigError(f'{name} must be a CANopen node id, an int in 1..127, got {value!r}')
    return value


@dataclass(frozen=True)
class JointDriveConfig:
    """One arm drive.

    Attributes:
        joint: Joint name (from :data:`rover_wbc.names.ARM_JOINTS`).
        node_id: CANopen node id, 1..127.
        torque_limit_nm: Commanded torques are clipped to ±this, Nm
            (at most the actuator's peak torque).
        rated_torque_nm: Rated torque of the drive (0x6076), the unit of the
            per-mille torque objects, Nm.
        counts_per_rev: Encoder counts per joint-output revolution.
    """

    joint: str
    node_id: int
    torque_limit_nm: float
    rated_torque_nm: float
    counts_per_rev: int

    def __post_init__(self) -> None:
        """Check the values."""
        if self.joint not in ARM_JOINTS:
            raise ConfigError(f'unknown arm joint {self.joint!r}; expected one of {ARM_JOINTS}')
        _node_id(f'{self.joint}.node_id', self.node_id)
        peak = JACO2_PEAK_TORQUE_NM[self.joint]
        limit = _positive(f'{self.joint}.torque_limit_nm', self.torque_limit_nm, peak)
        rated = _positive(f'{self.joint}.rated_torque_nm', self.rated_torque_nm)
        if limit / rated * 1000.0 > p.INT16_MAX:
            raise ConfigError(f'{self.joint}: torque_limit_nm {limit:g} is '
                              f'{limit / rated * 1000.0:.0f} per mille of rated_torque_nm '
                              f'{rated:g}, more than the int16 torque objects hold')
        cpr = self.counts_per_rev
        if isinstance(cpr, bool) or not isinstance(cpr, int) or not 1 <= cpr <= 2**31 - 1:
            raise ConfigError(f'{self.joint}.counts_per_rev must be an int in 1..2**31-1, '
                              f'got {cpr!r}')
        object.__setattr__(self, 'torque_limit_nm', limit)
        object.__setattr__(self, 'rated_torque_nm', rated)

    @property
    def max_torque_permille(self) -> int:
        """The drive-side torque limit written to 0x6072, per mille of rated torque."""
        return math.floor(self.torque_limit_nm / self.rated_torque_nm * 1000.0)


@dataclass(frozen=True)
class CanBusConfig:
    """One classic CAN bus of the arm.

    Attributes:
        channel: python-can channel (``can0`` for socketcan).
        bitrate: Nominal bit rate, bit/s (a CiA 301 rate).
        joints: Names of the joints whose drives are on this bus.
    """

    channel: str
    bitrate: int
    joints: tuple[str, ...]

    def __post_init__(self) -> None:
        """Check the values."""
        if not isinstance(self.channel, str) or not self.channel:
            raise ConfigError(f'bus channel must be a non-empty string, got {self.channel!r}')
        if self.bitrate not in CLASSIC_BITRATES or isinstance(self.bitrate, bool):
            raise ConfigError(f'bus {self.channel}: bitrate must be one of {CLASSIC_BITRATES} '
                              f'bit/s, got {self.bitrate!r}')
        joints = tuple(self.joints) if isinstance(self.joints, list | tuple) else None
        if not joints:
            raise ConfigError(f'bus {self.channel}: joints must be a non-empty list of '
                              f'arm joint names, got {self.joints!r}')
        object.__setattr__(self, 'joints', joints)


_ARM_KEYS = {
    'interface', 'arm_rate_hz', 'bus_load_limit', 'heartbeat_period_s', 'heartbeat_timeout_s',
    'master_node_id', 'master_heartbeat_period_s', 'drive_heartbeat_timeout_s',
    'watchdog_period_s', 'enable_timeout_s', 'sdo_timeout_s', 'buses', 'joints',
}
_JOINT_KEYS = {'node_id', 'torque_limit_nm', 'rated_torque_nm', 'counts_per_rev'}
_BUS_KEYS = {'channel', 'bitrate', 'joints'}


@dataclass(frozen=True)
class ArmBusConfig:
    """The arm's CAN buses and drives, checked, bus load included.

    Attributes:
        interface: python-can interface name (``socketcan``, ``pcan``, ``virtual``...).
        buses: The buses, each with its channel, bit rate and joints.
        drives: One :class:`JointDriveConfig` per joint, in ARM_JOINTS order.
        arm_rate_hz: Arm cycle rate: one SYNC and one command per drive per
            cycle, Hz; commands written faster are down-sampled to it.
        bus_load_limit: Highest accepted worst-case bus load, fraction in (0, 1].
        heartbeat_period_s: Drives' heartbeat producer time (0x1017), s.
        heartbeat_timeout_s: Master's consumer timeout per drive, s (> period).
        master_node_id: Node id of the master's own heartbeat.
        master_heartbeat_period_s: Master's heartbeat period, s.
        drive_heartbeat_timeout_s: Drives' consumer timeout of the master's
            heartbeat (0x1016), s (> master period).
        watchdog_period_s: Period of the heartbeat check in the cycle thread, s.
        enable_timeout_s: Time allowed for NMT start and CiA 402 enable, s.
        sdo_timeout_s: SDO response timeout, s.
        loads: Worst-case load of every bus (computed).
    """

    interface: str
    buses: tuple[CanBusConfig, ...]
    drives: tuple[JointDriveConfig, ...]
    arm_rate_hz: float = 100.0
    bus_load_limit: float = 0.7
    heartbeat_period_s: float = 0.010
    heartbeat_timeout_s: float = 0.030
    master_node_id: int = 127
    master_heartbeat_period_s: float = 0.010
    drive_heartbeat_timeout_s: float = 0.050
    watchdog_period_s: float = 0.002
    enable_timeout_s: float = 1.0
    sdo_timeout_s: float = 0.3
    loads: tuple[BusLoad, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        """Check every value and the bus load."""
        if not isinstance(self.interface, str) or not self.interface:
            raise ConfigError(f'interface must be a python-can interface name, '
                              f'got {self.interface!r}')
        setv = object.__setattr__
        setv(self, 'arm_rate_hz', _positive('arm_rate_hz', self.arm_rate_hz, MAX_ARM_RATE_HZ))
        setv(self, 'bus_load_limit', _positive('bus_load_limit', self.bus_load_limit, 1.0))
        for name in ('heartbeat_period_s', 'heartbeat_timeout_s', 'master_heartbeat_period_s',
                     'drive_heartbeat_timeout_s'):
            setv(self, name, _positive(name, getattr(self, name)))
            _whole_ms(name, getattr(self, name))
        for name in ('watchdog_period_s', 'enable_timeout_s', 'sdo_timeout_s'):
            setv(self, name, _positive(name, getattr(self, name)))
        if self.heartbeat_timeout_s <= self.heartbeat_period_s:
            raise ConfigError(f'heartbeat_timeout_s ({self.heartbeat_timeout_s:g} s) must '
                              f'exceed heartbeat_period_s ({self.heartbeat_period_s:g} s)')
        if self.drive_heartbeat_timeout_s <= self.master_heartbeat_period_s:
            raise ConfigError(
                f'drive_heartbeat_timeout_s ({self.drive_heartbeat_timeout_s:g} s) must exceed '
                f'master_heartbeat_period_s ({self.master_heartbeat_period_s:g} s)')
        if self.watchdog_period_s >= self.heartbeat_timeout_s:
            raise ConfigError(f'watchdog_period_s ({self.watchdog_period_s:g} s) must be '
                              f'shorter than heartbeat_timeout_s ({self.heartbeat_timeout_s:g} s)')
        _node_id('master_node_id', self.master_node_id)
        self._check_layout()
        layout = [(bus.channel, bus.bitrate, len(bus.joints)) for bus in self.buses]
        setv(self, 'loads', tuple(check_bus_loads(
            layout, self.arm_rate_hz, self.heartbeat_period_s, self.master_heartbeat_period_s,
            self.bus_load_limit)))

    def _check_layout(self) -> None:
        buses = tuple(self.buses) if isinstance(self.buses, list | tuple) else ()
        drives = tuple(self.drives) if isinstance(self.drives, list | tuple) else ()
        if not buses or not all(isinstance(b, CanBusConfig) for b in buses):
            raise ConfigError('buses must be a non-empty list of CanBusConfig')
        if not all(isinstance(d, JointDriveConfig) for d in drives):
            raise ConfigError('drives must be a list of JointDriveConfig')
        if tuple(d.joint for d in drives) != ARM_JOINTS:
            raise ConfigError(f'drives must be given for exactly the joints {ARM_JOINTS}, in '
                              f'that order; got {tuple(d.joint for d in drives)}')
        channels = [b.channel for b in buses]
        if len(set(channels)) != len(channels):
            raise ConfigError(f'bus channels must be distinct, got {channels}')
        placed = [j for b in buses for j in b.joints]
        if sorted(placed) != sorted(ARM_JOINTS):
            missing = sorted(set(ARM_JOINTS) - set(placed))
            extra = sorted(j for j in set(placed) if placed.count(j) > 1 or j not in ARM_JOINTS)
            raise ConfigError(f'every arm joint must be on exactly one bus; missing {missing}, '
                              f'unknown or repeated {extra}')
        by_joint = {d.joint: d for d in drives}
        for bus in buses:
            ids = [by_joint[j].node_id for j in bus.joints]
            if len(set(ids)) != len(ids):
                raise ConfigError(f'bus {bus.channel}: node ids must be distinct, got {ids}')
            if self.master_node_id in ids:
                raise ConfigError(f'bus {bus.channel}: master_node_id {self.master_node_id} '
                                  f'is also a drive node id')
        object.__setattr__(self, 'buses', buses)
        object.__setattr__(self, 'drives', drives)

    @property
    def arm_period_s(self) -> float:
        """Arm cycle period, s."""
        return 1.0 / self.arm_rate_hz

    @property
    def heartbeat_detection_bound_s(self) -> float:
        """Longest time from a drive's last heartbeat to the safe state, s.

        The consumer timeout plus two watchdog periods (the check runs every
        ``watchdog_period_s`` in the cycle thread, and an overdue heartbeat is
        confirmed once more one period later), not counting OS scheduling
        delays of that thread.
        """
        return self.heartbeat_timeout_s + 2.0 * self.watchdog_period_s

    def drive(self, joint: str) -> JointDriveConfig:
        """Return the drive configuration of ``joint``.

        Raises:
            ConfigError: If ``joint`` is not an arm joint.
        """
        for d in self.drives:
            if d.joint == joint:
                return d
        raise ConfigError(f'unknown arm joint {joint!r}; expected one of {ARM_JOINTS}')

    def replace(self, **changes) -> ArmBusConfig:
        """Return a copy with some fields changed (checked again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.name != 'loads'}
        values.update(changes)
        return ArmBusConfig(**values)

    @classmethod
    def from_dict(cls, data: Mapping) -> ArmBusConfig:
        """Build the configuration from the ``arm_can`` mapping of the YAML file.

        Raises:
            ConfigError: On unknown or missing keys, bad values, or a bus load
                above the limit.
        """
        if not isinstance(data, Mapping):
            raise ConfigError(f'arm_can must be a mapping, got {type(data).__name__}')
        unknown = set(data) - _ARM_KEYS
        if unknown:
            raise ConfigError(f'arm_can: unknown keys {sorted(unknown)}; '
                              f'allowed {sorted(_ARM_KEYS)}')
        for key in ('interface', 'buses', 'joints'):
            if key not in data:
                raise ConfigError(f'arm_can: missing key {key!r}')
        joints = data['joints']
        if not isinstance(joints, Mapping) or set(joints) != set(ARM_JOINTS):
            got = sorted(joints) if isinstance(joints, Mapping) else joints
            raise ConfigError(f'arm_can.joints must map exactly the joints {ARM_JOINTS}, '
                              f'got {got}')
        drives = []
        for name in ARM_JOINTS:
            entry = joints[name]
            if not isinstance(entry, Mapping) or set(entry) != _JOINT_KEYS:
                keys = sorted(entry) if isinstance(entry, Mapping) else entry
                raise ConfigError(f'arm_can.joints.{name} must have exactly the keys '
                                  f'{sorted(_JOINT_KEYS)}, got {keys}')
            drives.append(JointDriveConfig(joint=name, **entry))
        buses_data = data['buses']
        if not isinstance(buses_data, list) or not buses_data:
            raise ConfigError(f'arm_can.buses must be a non-empty list, got {buses_data!r}')
        buses = []
        for k, entry in enumerate(buses_data):
            if not isinstance(entry, Mapping) or set(entry) != _BUS_KEYS:
                keys = sorted(entry) if isinstance(entry, Mapping) else entry
                raise ConfigError(f'arm_can.buses[{k}] must have exactly the keys '
                                  f'{sorted(_BUS_KEYS)}, got {keys}')
            buses.append(CanBusConfig(**entry))
        scalars = {k: v for k, v in data.items() if k not in ('buses', 'joints')}
        return cls(buses=tuple(buses), drives=tuple(drives), **scalars)

    @classmethod
    def from_yaml(cls, path: str | Path) -> ArmBusConfig:
        """Load the configuration from a YAML file with a top-level ``arm_can`` mapping.

        Raises:
            ConfigError: If the file cannot be read or parsed, or as :meth:`from_dict`.
        """
        try:
            text = Path(path).read_text(encoding='utf-8')
            data = yaml.safe_load(text)
        except (OSError, yaml.YAMLError) as exc:
            raise ConfigError(f'cannot read arm bus configuration {path}: {exc}') from exc
        if not isinstance(data, Mapping) or 'arm_can' not in data:
            raise ConfigError(f'{path}: expected a top-level mapping with key arm_can')
        return cls.from_dict(data['arm_can'])
