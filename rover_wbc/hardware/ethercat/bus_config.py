"""Validated description of the rover's EtherCAT bus, loaded from YAML.

The YAML format is documented in docs/hardware_ethercat.md and exemplified by
config/ethercat_bus.yaml. Every value is checked when the file is loaded;
anything wrong (an unknown key, a missing joint, overlapping PDO entries, a
limit beyond what the PDO type can carry) raises
:class:`~rover_wbc.exceptions.ConfigError` naming the slave and the key.

Units: positions rad, velocities rad/s, torques Nm (all at the joint, i.e.
after the gear), periods s. Drive-side units: encoder counts (on the motor
shaft, so ``counts_per_rev * gear_ratio`` counts per joint revolution),
counts/s, and per mille of ``rated_torque_nm``.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import struct

from rover_wbc.config_files import config_path
from rover_wbc.exceptions import ConfigError
from rover_wbc.hardware.cia402 import ModeOfOperation
from rover_wbc.names import DRIVE_JOINTS, STEER_JOINTS

PDO_TYPES = {
    'int8': ('b', 1, -(2**7), 2**7 - 1),
    'uint8': ('B', 1, 0, 2**8 - 1),
    'int16': ('h', 2, -(2**15), 2**15 - 1),
    'uint16': ('H', 2, 0, 2**16 - 1),
    'int32': ('i', 4, -(2**31), 2**31 - 1),
    'uint32': ('I', 4, 0, 2**32 - 1),
}
"""PDO/SDO data types: name → (struct code, size in bytes, min, max)."""

RX_OBJECTS = {
    'controlword': (0x6040, 0, 'uint16'),
    'modes_of_operation': (0x6060, 0, 'int8'),
    'target_position': (0x607A, 0, 'int32'),
    'target_velocity': (0x60FF, 0, 'int32'),
    'target_torque': (0x6071, 0, 'int16'),
}
"""RxPDO (master → drive) entries every drive must map: name → (index, subindex, type)."""

TX_OBJECTS = {
    'statusword': (0x6041, 0, 'uint16'),
    'modes_of_operation_display': (0x6061, 0, 'int8'),
    'position_actual': (0x6064, 0, 'int32'),
    'velocity_actual': (0x606C, 0, 'int32'),
    'torque_actual': (0x6077, 0, 'int16'),
}
"""TxPDO (drive → master) entries every drive must map: name → (index, subindex, type)."""

TX_OPTIONAL_OBJECTS = {'error_code': (0x603F, 0, 'uint16')}
"""TxPDO entries a drive may map in addition."""

STEERING = 'steering'
"""Role of a steering drive (CSP)."""
WHEEL = 'wheel'
"""Role of a wheel drive (CST or CSV)."""

_MODE_NAMES = {'csp': ModeOfOperation.CSP, 'csv': ModeOfOperation.CSV, 'cst': ModeOfOperation.CST}


def _fail(where: str, msg: str) -> ConfigError:
    return ConfigError(f'{where}: {msg}')


def _keys(where: str, d, required: set, optional: set = frozenset()) -> None:
    if not isinstance(d, dict):
        raise _fail(where, f'expected a mapping, got {type(d).__name__}')
    missing = required - set(d)
    if missing:
        raise _fail(where, f'missing key(s) {sorted(missing)}')
    unknown = set(d) - required - set(optional)
    if unknown:
        raise _fail(where, f'unknown key(s) {sorted(unknown)}')


def _int(where: str, v, lo: int | None = None, hi: int | None = None) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise _fail(where, f'expected an integer, got {v!r}')
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise _fail(where, f'{v} is outside [{lo}, {hi}]')
    return v


def _float(where: str, v, positive: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise _fail(where, f'expected a number, got {v!r}')
    f = float(v)
    if not math.isfinite(f):
        raise _fail(where, f'expected a finite number, got {v!r}')
    if positive and f <= 0.0:
        raise _fail(where, f'expected a positive number, got {v!r}')
    return f


def _bool(where: str, v) -> bool:
    if not isinstance(v, bool):
        raise _fail(where, f'expected true or false, got {v!r}')
    return v


@dataclasses.dataclass(frozen=True)
class PdoEntry:
    """One object mapped into a PDO.

    Attributes:
        name: rover_wbc name of the entry (e.g. 'controlword').
        index: Object dictionary index (e.g. 0x6040).
        subindex: Object dictionary subindex.
        type: Data type name, a key of :data:`PDO_TYPES`.
        offset: Byte offset of the entry in the slave's PDO image.
    """

    name: str
    index: int
    subindex: int
    type: str
    offset: int

    @property
    def size(self) -> int:
        """Size of the entry in bytes."""
        return PDO_TYPES[self.type][1]

    @property
    def struct_code(self) -> str:
        """The :mod:`struct` format character of the entry (little endian is implied)."""
        return PDO_TYPES[self.type][0]


@dataclasses.dataclass(frozen=True)
class PdoMap:
    """The entries of one direction (RxPDO or TxPDO) of a slave, sorted by offset.

    Attributes:
        entries: The entries, sorted by offset, non-overlapping.
        size: Size of the PDO image in bytes (end of the last entry).
    """

    entries: tuple[PdoEntry, ...]
    size: int

    def entry(self, name: str) -> PdoEntry:
        """Return the entry called ``name``.

        Raises:
            ConfigError: If there is no such entry.
        """
        for e in self.entries:
            if e.name == name:
                return e
        raise ConfigError(f'PDO has no entry {name!r}')

    def has(self, name: str) -> bool:
        """Return True if the map has an entry called ``name``."""
        return any(e.name == name for e in self.entries)

    def struct_format(self) -> tuple[str, tuple[str, ...]]:
        """Return a little-endian :mod:`struct` format covering the image, and the entry names.

        Gaps between entries become pad bytes, so ``struct.unpack`` of the
        whole image yields the values of ``entries`` in order.
        """
        fmt = '<'
        pos = 0
        for e in self.entries:
            if e.offset > pos:
                fmt += f'{e.offset - pos}x'
            fmt += e.struct_code
            pos = e.offset + e.size
        return fmt, tuple(e.name for e in self.entries)

    @classmethod
    def from_list(cls, where: str, items, required: dict, optional: dict) -> PdoMap:
        """Build and validate a map from a list of entry mappings (the YAML form)."""
        if not isinstance(items, list) or not items:
            raise _fail(where, 'expected a non-empty list of PDO entries')
        entries = []
        names = set()
        for k, item in enumerate(items):
            w = f'{where}[{k}]'
            _keys(w, item, {'name', 'index', 'subindex', 'type', 'offset'})
            name = item['name']
            if name in names:
                raise _fail(w, f'duplicate entry {name!r}')
            names.add(name)
            allowed = {**required, **optional}
            if name not in allowed:
                raise _fail(w, f'unknown entry {name!r}; known: {sorted(allowed)}')
            index = _int(f'{w}.index', item['index'], 0, 0xFFFF)
            subindex = _int(f'{w}.subindex', item['subindex'], 0, 0xFF)
            typ = item['type']
            if typ not in PDO_TYPES:
                raise _fail(f'{w}.type', f'unknown type {typ!r}; known: {sorted(PDO_TYPES)}')
            std_index, std_sub, std_type = allowed[name]
            if (index, subindex) != (std_index, std_sub):
                raise _fail(
                    w,
                    f'{name} must map object {std_index:#06x}:{std_sub}, '
                    f'got {index:#06x}:{subindex}',
                )
            if typ != std_type:
                raise _fail(f'{w}.type', f'{name} must be {std_type}, got {typ}')
            offset = _int(f'{w}.offset', item['offset'], 0, 1024)
            entries.append(PdoEntry(name, index, subindex, typ, offset))
        missing = set(required) - names
        if missing:
            raise _fail(where, f'missing entries {sorted(missing)}')
        entries.sort(key=lambda e: e.offset)
        for a, b in zip(entries, entries[1:], strict=False):
            if a.offset + a.size > b.offset:
                raise _fail(where, f'entries {a.name!r} and {b.name!r} overlap')
        last = entries[-1]
        return cls(tuple(entries), last.offset + last.size)


@dataclasses.dataclass(frozen=True)
class Scaling:
    """Conversion between drive units and SI joint units.

    Attributes:
        counts_per_rev: Encoder counts per motor revolution.
        gear_ratio: Motor revolutions per joint revolution (100 for a 100:1 gear).
        rated_torque_nm: Joint torque in Nm that 1000 per mille of target and
            actual torque stand for (for drives whose per mille refers to the
            motor's rated torque 0x6076, this is that torque times the gear ratio).
        direction: +1, or -1 if the drive's positive direction is the joint's negative.
        position_offset_rad: Joint position in rad at zero encoder counts.
    """

    counts_per_rev: int
    gear_ratio: float
    rated_torque_nm: float
    direction: int = 1
    position_offset_rad: float = 0.0

    @property
    def counts_per_rad(self) -> float:
        """Encoder counts per radian of joint motion."""
        return self.counts_per_rev * self.gear_ratio / (2.0 * math.pi)

    def position_to_counts(self, position_rad: float) -> int:
        """Joint position (rad) → target position (counts), rounded."""
        return round((position_rad - self.position_offset_rad) * self.direction
                     * self.counts_per_rad)

    def counts_to_position(self, counts: float) -> float:
        """Position actual (counts, possibly unwrapped beyond int32) → joint position (rad)."""
        return counts * self.direction / self.counts_per_rad + self.position_offset_rad

    def velocity_to_counts(self, velocity_rad_s: float) -> int:
        """Joint velocity (rad/s) → target velocity (counts/s), rounded."""
        return round(velocity_rad_s * self.direction * self.counts_per_rad)

    def counts_to_velocity(self, counts_s: float) -> float:
        """Velocity actual (counts/s) → joint velocity (rad/s)."""
        return counts_s * self.direction / self.counts_per_rad

    def torque_to_permille(self, torque_nm: float) -> int:
        """Joint torque (Nm) → target torque (per mille of rated), rounded."""
        return round(torque_nm * self.direction * 1000.0 / self.rated_torque_nm)

    def permille_to_torque(self, permille: float) -> float:
        """Torque actual (per mille of rated) → joint torque (Nm)."""
        return permille * self.direction * self.rated_torque_nm / 1000.0


@dataclasses.dataclass(frozen=True)
class Limits:
    """Command limits of one joint, enforced before anything is written to the bus.

    Attributes:
        position_min_rad: Lowest position target (steering), None for continuous joints.
        position_max_rad: Highest position target (steering), None for continuous joints.
        velocity_max_rad_s: Largest |velocity| target; for CSP drives also the
            largest step of the position target per cycle divided by the period.
        torque_max_nm: Largest |torque| target.
    """

    position_min_rad: float | None
    position_max_rad: float | None
    velocity_max_rad_s: float
    torque_max_nm: float


@dataclasses.dataclass(frozen=True)
class StartupSdo:
    """An SDO written in PRE-OP before the slave is taken to SAFE-OP.

    Attributes:
        index: Object index.
        subindex: Object subindex.
        type: Data type name, a key of :data:`PDO_TYPES`.
        value: Integer value (within the type's range).
    """

    index: int
    subindex: int
    type: str
    value: int

    def encode(self) -> bytes:
        """Return the value as little-endian bytes of its type."""
        return struct.pack('<' + PDO_TYPES[self.type][0], self.value)


@dataclasses.dataclass(frozen=True)
class SlaveConfig:
    """One CiA 402 drive on the bus.

    Attributes:
        name: Joint name (from rover_wbc.names STEER_JOINTS / DRIVE_JOINTS).
        role: :data:`STEERING` or :data:`WHEEL`.
        position: 1-based position on the bus, or None if addressed by alias.
        alias: Configured station alias (ESC register 0x0012), or None.
        vendor_id: Expected EtherCAT vendor id.
        product_code: Expected product code.
        revision: Expected revision number, or None to accept any.
        mode: Mode of operation at start-up (CSP for steering; CST or CSV for wheels).
        rx: RxPDO map (master → drive).
        tx: TxPDO map (drive → master).
        scaling: Unit conversion.
        limits: Command limits.
        startup_sdos: SDOs written in PRE-OP, in order.
    """

    name: str
    role: str
    position: int | None
    alias: int | None
    vendor_id: int
    product_code: int
    revision: int | None
    mode: ModeOfOperation
    rx: PdoMap
    tx: PdoMap
    scaling: Scaling
    limits: Limits
    startup_sdos: tuple[StartupSdo, ...] = ()


@dataclasses.dataclass(frozen=True)
class BusConfig:
    """The whole EtherCAT bus: interface, timing, safety thresholds and the eight drives.

    Attributes:
        interface: Network interface of the master (e.g. 'enp3s0').
        cycle_period_s: Bus cycle period in s (0.001 for 1 kHz).
        distributed_clocks: Use distributed clocks (SYNC0 at the cycle period)
            where the slaves offer them.
        wkc_error_cycles: Consecutive cycles with a wrong working counter that
            make a bus fault (1 = the first wrong cycle).
        receive_timeout_us: Timeout of ``receive_processdata`` in µs.
        state_timeout_s: Time allowed for each EtherCAT state change at bring-up.
        enable_timeout_s: Time allowed for the CiA 402 drives to reach OPERATION_ENABLED.
        standstill_velocity_rad_s: |wheel velocity| below which a wheel counts
            as stopped (for a CST ↔ CSV mode switch).
        mode_switch_timeout_s: Time allowed for a drive to display a new mode.
        slaves: The drives, steering first then wheels, each in the order of
            rover_wbc.names (fl, fr, rl, rr).
    """

    interface: str
    cycle_period_s: float
    distributed_clocks: bool
    wkc_error_cycles: int
    receive_timeout_us: int
    state_timeout_s: float
    enable_timeout_s: float
    standstill_velocity_rad_s: float
    mode_switch_timeout_s: float
    slaves: tuple[SlaveConfig, ...]

    def slave(self, name: str) -> SlaveConfig:
        """Return the slave driving joint ``name``.

        Raises:
            ConfigError: If no slave drives that joint.
        """
        for s in self.slaves:
            if s.name == name:
                return s
        raise ConfigError(f'no EtherCAT slave drives joint {name!r}')

    @property
    def steering(self) -> tuple[SlaveConfig, ...]:
        """The four steering drives in STEER_JOINTS order."""
        return tuple(self.slave(n) for n in STEER_JOINTS)

    @property
    def wheels(self) -> tuple[SlaveConfig, ...]:
        """The four wheel drives in DRIVE_JOINTS order."""
        return tuple(self.slave(n) for n in DRIVE_JOINTS)

    def with_interface(self, interface: str) -> BusConfig:
        """Return a copy using another network interface.

        Raises:
            ConfigError: If the name is empty or longer than 15 characters.
        """
        _check_interface('interface', interface)
        return dataclasses.replace(self, interface=interface)

    @classmethod
    def from_dict(cls, d: dict) -> BusConfig:
        """Build and validate the configuration from its YAML mapping.

        Raises:
            ConfigError: On any missing, unknown or invalid value.
        """
        where = 'ethercat bus'
        _keys(where, d, {'interface', 'slaves'}, {
            'cycle_period_s', 'distributed_clocks', 'wkc_error_cycles', 'receive_timeout_us',
            'state_timeout_s', 'enable_timeout_s', 'standstill_velocity_rad_s',
            'mode_switch_timeout_s', 'pdo_templates',
        })
        interface = _check_interface('interface', d['interface'])
        period = _float('cycle_period_s', d.get('cycle_period_s', 0.001), positive=True)
        if not 1e-4 <= period <= 0.1:
            raise _fail('cycle_period_s', f'{period} s is outside [0.0001, 0.1]')
        dc = _bool('distributed_clocks', d.get('distributed_clocks', True))
        wkc_cycles = _int('wkc_error_cycles', d.get('wkc_error_cycles', 3), 1, 1000)
        rx_timeout = _int('receive_timeout_us', d.get('receive_timeout_us', 2000), 100, 100_000)
        state_timeout = _float('state_timeout_s', d.get('state_timeout_s', 3.0), positive=True)
        enable_timeout = _float('enable_timeout_s', d.get('enable_timeout_s', 1.0), positive=True)
        standstill = _float('standstill_velocity_rad_s',
                            d.get('standstill_velocity_rad_s', 0.05), positive=True)
        switch_timeout = _float('mode_switch_timeout_s', d.get('mode_switch_timeout_s', 0.1),
                                positive=True)
        items = d['slaves']
        if not isinstance(items, list):
            raise _fail('slaves', 'expected a list of slaves')
        slaves = tuple(_slave_from_dict(f'slaves[{k}]', s) for k, s in enumerate(items))
        expected = set(STEER_JOINTS) | set(DRIVE_JOINTS)
        names = [s.name for s in slaves]
        if sorted(names) != sorted(expected):
            raise _fail('slaves', f'need exactly one slave per joint {sorted(expected)}, '
                                  f'got {names}')
        positions = [s.position for s in slaves if s.position is not None]
        if len(set(positions)) != len(positions):
            raise _fail('slaves', f'duplicate bus positions {sorted(positions)}')
        if positions and max(positions) > len(slaves):
            raise _fail('slaves', f'bus position {max(positions)} beyond {len(slaves)} slaves')
        aliases = [s.alias for s in slaves if s.alias is not None]
        if len(set(aliases)) != len(aliases):
            raise _fail('slaves', f'duplicate aliases {sorted(aliases)}')
        order = {n: k for k, n in enumerate(STEER_JOINTS + DRIVE_JOINTS)}
        slaves = tuple(sorted(slaves, key=lambda s: order[s.name]))
        return cls(interface, period, dc, wkc_cycles, rx_timeout, state_timeout,
                   enable_timeout, standstill, switch_timeout, slaves)


def _check_interface(where: str, name) -> str:
    if not isinstance(name, str) or not name or len(name) > 15 or '/' in name or ' ' in name:
        raise _fail(where, f'expected a network interface name of 1-15 characters, got {name!r}')
    return name


def _slave_from_dict(where: str, d) -> SlaveConfig:
    _keys(where, d, {'name', 'vendor_id', 'product_code', 'mode', 'pdo', 'scaling', 'limits'},
          {'position', 'alias', 'revision', 'startup_sdos'})
    name = d['name']
    if name in STEER_JOINTS:
        role = STEERING
    elif name in DRIVE_JOINTS:
        role = WHEEL
    else:
        raise _fail(f'{where}.name', f'{name!r} is neither a steering joint {STEER_JOINTS} '
                                     f'nor a drive joint {DRIVE_JOINTS}')
    where = f'slave {name}'
    position = d.get('position')
    alias = d.get('alias')
    if (position is None) == (alias is None):
        raise _fail(where, 'give exactly one of position (1-based) and alias')
    if position is not None:
        position = _int(f'{where}.position', position, 1, 0xFFFF)
    if alias is not None:
        alias = _int(f'{where}.alias', alias, 1, 0xFFFF)
    vendor = _int(f'{where}.vendor_id', d['vendor_id'], 0, 0xFFFFFFFF)
    product = _int(f'{where}.product_code', d['product_code'], 0, 0xFFFFFFFF)
    revision = d.get('revision')
    if revision is not None:
        revision = _int(f'{where}.revision', revision, 0, 0xFFFFFFFF)
    mode_name = d['mode']
    if mode_name not in _MODE_NAMES:
        raise _fail(f'{where}.mode', f'expected one of {sorted(_MODE_NAMES)}, got {mode_name!r}')
    mode = _MODE_NAMES[mode_name]
    if role == STEERING and mode is not ModeOfOperation.CSP:
        raise _fail(f'{where}.mode', f'steering drives run in csp, got {mode_name}')
    if role == WHEEL and mode not in (ModeOfOperation.CST, ModeOfOperation.CSV):
        raise _fail(f'{where}.mode', f'wheel drives run in cst or csv, got {mode_name}')
    pdo = d['pdo']
    _keys(f'{where}.pdo', pdo, {'rx', 'tx'})
    rx = PdoMap.from_list(f'{where}.pdo.rx', pdo['rx'], RX_OBJECTS, {})
    tx = PdoMap.from_list(f'{where}.pdo.tx', pdo['tx'], TX_OBJECTS, TX_OPTIONAL_OBJECTS)
    sc = d['scaling']
    _keys(f'{where}.scaling', sc, {'counts_per_rev', 'gear_ratio', 'rated_torque_nm'},
          {'direction', 'position_offset_rad'})
    direction = sc.get('direction', 1)
    if direction not in (1, -1) or isinstance(direction, bool):
        raise _fail(f'{where}.scaling.direction', f'expected 1 or -1, got {direction!r}')
    scaling = Scaling(
        counts_per_rev=_int(f'{where}.scaling.counts_per_rev', sc['counts_per_rev'], 1, 2**31),
        gear_ratio=_float(f'{where}.scaling.gear_ratio', sc['gear_ratio'], positive=True),
        rated_torque_nm=_float(f'{where}.scaling.rated_torque_nm', sc['rated_torque_nm'],
                               positive=True),
        direction=direction,
        position_offset_rad=_float(f'{where}.scaling.position_offset_rad',
                                   sc.get('position_offset_rad', 0.0)),
    )
    lim = d['limits']
    _keys(f'{where}.limits', lim, {'velocity_max_rad_s', 'torque_max_nm'},
          {'position_min_rad', 'position_max_rad'})
    pmin, pmax = lim.get('position_min_rad'), lim.get('position_max_rad')
    if role == STEERING:
        if pmin is None or pmax is None:
            raise _fail(f'{where}.limits', 'steering drives need position_min_rad and '
                                           'position_max_rad')
        pmin = _float(f'{where}.limits.position_min_rad', pmin)
        pmax = _float(f'{where}.limits.position_max_rad', pmax)
        if not pmin < pmax:
            raise _fail(f'{where}.limits', f'position_min_rad {pmin} must be below '
                                           f'position_max_rad {pmax}')
        for p in (pmin, pmax):
            if abs(scaling.position_to_counts(p)) > 2**31 - 1:
                raise _fail(f'{where}.limits', f'position {p} rad exceeds the int32 target')
    elif pmin is not None or pmax is not None:
        raise _fail(f'{where}.limits', 'wheel joints are continuous: no position limits')
    vmax = _float(f'{where}.limits.velocity_max_rad_s', lim['velocity_max_rad_s'], positive=True)
    tmax = _float(f'{where}.limits.torque_max_nm', lim['torque_max_nm'], positive=True)
    if abs(scaling.velocity_to_counts(vmax)) > 2**31 - 1:
        raise _fail(f'{where}.limits.velocity_max_rad_s', f'{vmax} rad/s exceeds the int32 '
                                                         'target velocity')
    if abs(scaling.torque_to_permille(tmax)) > 2**15 - 1:
        raise _fail(f'{where}.limits.torque_max_nm', f'{tmax} Nm exceeds the int16 target '
                                                     f'torque ({scaling.rated_torque_nm} Nm '
                                                     'rated)')
    limits = Limits(pmin, pmax, vmax, tmax)
    sdos = []
    for k, s in enumerate(d.get('startup_sdos') or []):
        w = f'{where}.startup_sdos[{k}]'
        _keys(w, s, {'index', 'subindex', 'type', 'value'})
        typ = s['type']
        if typ not in PDO_TYPES:
            raise _fail(f'{w}.type', f'unknown type {typ!r}; known: {sorted(PDO_TYPES)}')
        _, _, lo, hi = PDO_TYPES[typ]
        sdos.append(StartupSdo(_int(f'{w}.index', s['index'], 0x1000, 0xFFFF),
                               _int(f'{w}.subindex', s['subindex'], 0, 0xFF), typ,
                               _int(f'{w}.value', s['value'], lo, hi)))
    return SlaveConfig(name, role, position, alias, vendor, product, revision, mode, rx, tx,
                       scaling, limits, tuple(sdos))


def load_bus_config(path) -> BusConfig:
    """Load and validate a bus description from a YAML file.

    Args:
        path: Path of the YAML file (str or os.PathLike).

    Returns:
        The validated configuration.

    Raises:
        ConfigError: If the file is missing, not YAML, or any value is invalid.
    """
    import yaml

    p = pathlib.Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ConfigError(f'cannot read EtherCAT bus config {p}: {exc}') from exc
    try:
        d = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f'{p} is not valid YAML: {exc}') from exc
    try:
        return BusConfig.from_dict(d)
    except ConfigError as exc:
        raise ConfigError(f'{p}: {exc}') from exc


def default_config_path() -> pathlib.Path:
    """Return the path of config/ethercat_bus.yaml (source tree or installed share/).

    Raises:
        ConfigError: If it is found in neither place.
    """
    return config_path('ethercat_bus.yaml')
