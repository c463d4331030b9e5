"""The CANopen arm backend: six CiA 402 drives in cyclic synchronous torque over CAN.

Bring-up (:meth:`CanArmBus.start`): NMT PRE-OPERATIONAL, SDO configuration
of every drive (device type, supported modes 0x6502, rated torque 0x6076
checked against the configuration, drive-side torque limit 0x6072, quick
stop and abort-connection option codes, CST mode, cycle period, master
heartbeat consumer, the PDO mapping of :mod:`.protocol`, heartbeat producer),
NMT OPERATIONAL (confirmed by every drive's heartbeat), then the CiA 402
power state machine up to OPERATION ENABLED through the cyclic controlword.

Cycle (one per ``1 / arm_rate_hz``, in a thread): on each bus one RPDO per
drive (controlword, target torque) then one SYNC; the drives apply the
command at the SYNC and answer with their TPDOs. The torque sent is the
latest :meth:`CanArmBus.write` (sample and hold: commands written faster than
the arm rate are down-sampled to it), clipped to the configured limits
before it is encoded.

Faults: a drive's heartbeat older than ``heartbeat_timeout_s`` (checked
every ``watchdog_period_s``), its TPDOs missing for as many cycles (at least
3), a drive in FAULT or out of OPERATION ENABLED,
a heartbeat with an NMT state other than OPERATIONAL, an error-passive or
bus-off controller (python-can ``bus.state`` or SocketCAN error frames), or
a failed send. On the first fault the arm enters its safe mode: every drive
gets the CiA 402 quick stop (controlword 0x0002, target torque 0, then a
SYNC), which with quick stop option code 6 holds the joint by damping in
QUICK STOP ACTIVE; the faulted bus then gets no more frames (its master
heartbeat stops too, so every drive on it also falls into its own
abort-connection quick stop, 0x6007 = 3), the other buses keep cycling with
the quick-stop controlword so their feedback keeps coming. :meth:`write`
raises :class:`~rover_wbc.exceptions.BusFaultError` naming the device until
:meth:`CanArmBus.reset`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
import logging
import math
import threading
import time

import can
import canopen
from canopen.sdo import SdoAbortedError, SdoCommunicationError
import numpy as np

from rover_wbc.exceptions import BusFaultError, ConfigError, ProtocolError, check_vector
from rover_wbc.hardware.can_arm import protocol as p
from rover_wbc.hardware.can_arm.arm_backend import ArmBackend
from rover_wbc.hardware.can_arm.arm_bus_config import ArmBusConfig, CanBusConfig
from rover_wbc.hardware.can_arm.arm_states import ArmStates, FaultRecord
from rover_wbc.hardware.cia402 import (
    CMD_DISABLE_VOLTAGE,
    CMD_QUICK_STOP,
    Cia402Drive,
    PowerState,
    decode_statusword,
)
from rover_wbc.names import ARM_JOINTS

logger = logging.getLogger(__name__)

BusFactory = Callable[[str, CanBusConfig], can.BusABC]
"""Builds the python-can bus of one arm bus from the interface name and its config."""

# SocketCAN error frame bits (linux/can/error.h), as python-can delivers them.
_CAN_ERR_CRTL = 0x004
_CAN_ERR_BUSOFF = 0x040
_CAN_ERR_CRTL_RX_PASSIVE = 0x10
_CAN_ERR_CRTL_TX_PASSIVE = 0x20

_RUNNING, _HOLD, _STOPPED = 'running', 'hold', 'stopped'


def default_bus_factory(interface: str, bus_config: CanBusConfig) -> can.BusABC:
    """Open a python-can bus with the configured interface, channel and bit rate."""
    return can.Bus(interface=interface, channel=bus_config.channel,
                   bitrate=bus_config.bitrate)


@dataclass(frozen=True)
class CycleStats:
    """Counters of the arm cycle (for diagnostics and the benchmark).

    Attributes:
        cycles: Arm cycles run (SYNCs sent per bus) since start.
        feedback_complete: Cycles after which every drive's TPDO1 and TPDO2
            for that cycle's SYNC had arrived before the next cycle began.
        commands_written: Calls of :meth:`CanArmBus.write` accepted.
        overruns: Cycles started more than one period late (the schedule
            was then re-based).
        sync_intervals_s: Intervals between the last (up to 20 000)
            consecutive SYNCs on the first bus, s, read-only.
    """

    cycles: int
    feedback_complete: int
    commands_written: int
    overruns: int
    sync_intervals_s: np.ndarray

    @property
    def feedback_fraction(self) -> float:
        """Fraction of judged cycles with all TPDOs back in time (nan before any)."""
        judged = max(self.cycles - 1, 0)
        return self.feedback_complete / judged if judged else float('nan')


class _ErrorFrameListener(can.Listener):
    """Records SocketCAN error frames (error passive, bus off) of one bus."""

    def __init__(self) -> None:
        self.kind: str | None = None
        self.detail = ''

    def on_message_received(self, msg: can.Message) -> None:
        if not msg.is_error_frame:
            return
        err = msg.arbitration_id
        data = bytes(msg.data)
        if err & _CAN_ERR_BUSOFF:
            self.kind, self.detail = 'bus_off', f'error frame {err:#x}: bus off'
        elif err & _CAN_ERR_CRTL and len(data) > 1 and data[1] & (
                _CAN_ERR_CRTL_RX_PASSIVE | _CAN_ERR_CRTL_TX_PASSIVE):
            if self.kind is None:
                self.kind = 'error_passive'
                self.detail = f'error frame {err:#x}, controller status {data[1]:#04x}'


class _Drive:
    """Master-side record of one drive: its node, state machine and latest feedback."""

    def __init__(self, index: int, config, node: canopen.RemoteNode, channel: str) -> None:
        self.index = index
        self.config = config
        self.node = node
        self.name = f'{config.joint} (node {config.node_id} on {channel})'
        self.cia = Cia402Drive(config.joint)
        self.rpdo_cob = p.RPDO1_BASE + config.node_id
        self.tpdo1_cob = p.TPDO1_BASE + config.node_id
        self.tpdo2_cob = p.TPDO2_BASE + config.node_id
        self.heartbeat_cob = p.HEARTBEAT_BASE + config.node_id
        self.last_heartbeat_s: float | None = None
        self.nmt_state: int | None = None
        self.statusword: int | None = None
        self.position_counts = 0
        self.velocity_counts = 0
        self.torque_permille = 0
        self.rx1_cycle = -1
        self.rx2_cycle = -1

    def emcy_detail(self) -> str:
        log = self.node.emcy.log
        return f', last EMCY {log[-1].code:#06x}' if log else ''


class _Link:
    """One CAN bus: the canopen network and the drives on it."""

    def __init__(self, config: CanBusConfig, network: canopen.Network,
                 errors: _ErrorFrameListener) -> None:
        self.config = config
        self.network = network
        self.errors = errors
        self.drives: list[_Drive] = []
        self.mode = _RUNNING
        self.master_heartbeat = None


class CanArmBus(ArmBackend):
    """CANopen CiA 402 cyclic-torque backend of the Jaco2 arm (see the module docstring).

    Args:
        config: The checked bus configuration.
        bus_factory: Opens the python-can bus of each :class:`CanBusConfig`
            (default: ``can.Bus(interface, channel, bitrate)``).

    Thread use: :meth:`write` and :meth:`read` may be called from any thread
    while the cycle thread runs; :meth:`start`, :meth:`stop`, :meth:`reset`
    from one controlling thread. Without :meth:`start`, :meth:`open`,
    :meth:`enable` and :meth:`step` run the same steps under the caller's
    control.
    """

    def __init__(self, config: ArmBusConfig, bus_factory: BusFactory | None = None) -> None:
        """Keep the configuration; nothing is opened before :meth:`open` or :meth:`start`."""
        if not isinstance(config, ArmBusConfig):
            raise ConfigError(f'config must be an ArmBusConfig, got {type(config).__name__}')
        self.config = config
        self._bus_factory = bus_factory or default_bus_factory
        self._links: list[_Link] = []
        self._drives: list[_Drive | None] = [None] * len(ARM_JOINTS)
        self._limits_nm = np.array([d.torque_limit_nm for d in config.drives])
        self._rated_nm = [d.rated_torque_nm for d in config.drives]
        self._max_permille = [d.max_torque_permille for d in config.drives]
        # Feedback may lag by as long as a heartbeat may (same scheduling margin), >= 3 cycles.
        self._stale_cycles = max(3, math.ceil(config.heartbeat_timeout_s * config.arm_rate_hz))
        self._command = (0,) * len(ARM_JOINTS)
        self._command_lock = threading.Lock()
        self._faults: list[FaultRecord] = []
        self._fault_lock = threading.Lock()
        self._enabled = False
        self._cycle = 0
        self._cycle_stamp_s = 0.0
        self._feedback_complete = 0
        self._writes = 0
        self._overruns = 0
        self._sync_times: deque[float] = deque(maxlen=20_001)
        self._thread: threading.Thread | None = None
        self._stop_event = threading.Event()
        self._step_lock = threading.Lock()

    # ------------------------------------------------------------------ bring-up
    def open(self) -> None:
        """Open the buses, configure every drive over SDO and start NMT.

        Raises:
            BusFaultError: If a drive does not answer, is not a CiA 402 drive
                with CST, or does not report OPERATIONAL in time.
            ConfigError: If a drive's rated torque 0x6076 differs from the configuration.
        """
        if self._links:
            raise BusFaultError('arm', 'open() called twice; stop() first')
        try:
            for bus_config in self.config.buses:
                self._open_link(bus_config)
            for link in self._links:
                for drive in link.drives:
                    drive.node.nmt.state = 'PRE-OPERATIONAL'
            for link in self._links:
                for drive in link.drives:
                    self._configure(link, drive)
                self._start_master_heartbeat(link)
            for link in self._links:
                for drive in link.drives:
                    drive.node.nmt.state = 'OPERATIONAL'
            self._wait_operational()
        except BaseException:
            self._close_links()
            raise

    def _open_link(self, bus_config: CanBusConfig) -> None:
        try:
            bus = self._bus_factory(self.config.interface, bus_config)
        except (can.CanError, OSError, ValueError) as exc:
            raise BusFaultError(f'bus {bus_config.channel}', f'cannot open: {exc}') from exc
        network = canopen.Network(bus)
        network.NOTIFIER_CYCLE = 0.1   # receive-thread poll: bounds the time to close the bus
        errors = _ErrorFrameListener()
        network.listeners.append(errors)
        network.connect()
        link = _Link(bus_config, network, errors)
        self._links.append(link)
        for joint in bus_config.joints:
            cfg = self.config.drive(joint)
            od = p.build_object_dictionary(cfg.node_id, cfg.rated_torque_nm)
            node = canopen.RemoteNode(cfg.node_id, od)
            node.sdo.RESPONSE_TIMEOUT = self.config.sdo_timeout_s
            network.add_node(node)
            drive = _Drive(ARM_JOINTS.index(joint), cfg, node, bus_config.channel)
            link.drives.append(drive)
            self._drives[drive.index] = drive
            network.subscribe(drive.heartbeat_cob, self._heartbeat_callback(drive))
            network.subscribe(drive.tpdo1_cob, self._tpdo1_callback(drive))
            network.subscribe(drive.tpdo2_cob, self._tpdo2_callback(drive))

    def _heartbeat_callback(self, drive: _Drive):
        def on_heartbeat(can_id: int, data: bytearray, timestamp: float) -> None:
            if data:
                drive.nmt_state = data[0] & 0x7F
                drive.last_heartbeat_s = time.monotonic()
        return on_heartbeat

    def _tpdo1_callback(self, drive: _Drive):
        unpack, size = p.TPDO1_STRUCT.unpack, p.TPDO1_STRUCT.size

        def on_tpdo1(can_id: int, data: bytearray, timestamp: float) -> None:
            if len(data) == size:
                drive.statusword, drive.position_counts = unpack(data)
                drive.rx1_cycle = self._cycle
        return on_tpdo1

    def _tpdo2_callback(self, drive: _Drive):
        unpack, size = p.TPDO2_STRUCT.unpack, p.TPDO2_STRUCT.size

        def on_tpdo2(can_id: int, data: bytearray, timestamp: float) -> None:
            if len(data) == size:
                drive.velocity_counts, drive.torque_permille = unpack(data)
                drive.rx2_cycle = self._cycle
        return on_tpdo2

    def _configure(self, link: _Link, drive: _Drive) -> None:
        """Check and configure one drive over SDO (in PRE-OPERATIONAL)."""
        cfg, sdo = drive.config, drive.node.sdo
        try:
            device_type = sdo[p.IDX_DEVICE_TYPE].raw
            if device_type & 0xFFFF != 402:
                raise BusFaultError(drive.name, f'device type 0x1000 = {device_type:#010x} '
                                    f'is not a CiA 402 drive')
            modes = sdo[p.IDX_SUPPORTED_MODES].raw
            if not modes & p.SUPPORTED_MODE_CST_BIT:
                raise BusFaultError(drive.name, f'0x6502 supported drive modes = {modes:#x} '
                                    f'lacks cyclic synchronous torque (bit 9)')
            rated_mnm = sdo[p.IDX_RATED_TORQUE].raw
            if rated_mnm != round(cfg.rated_torque_nm * 1000.0):
                raise ConfigError(f'{cfg.joint}: rated_torque_nm is {cfg.rated_torque_nm:g} Nm '
                                  f'in the configuration but drive node {cfg.node_id} reports '
                                  f'0x6076 = {rated_mnm} mNm')
            sdo[p.IDX_MAX_TORQUE].raw = cfg.max_torque_permille
            sdo[p.IDX_QUICK_STOP_OPTION].raw = p.QUICK_STOP_OPTION_HOLD
            sdo[p.IDX_ABORT_CONNECTION].raw = p.ABORT_CONNECTION_QUICK_STOP
            sdo[p.IDX_MODES_OF_OPERATION].raw = p.CST
            sdo[p.IDX_CYCLE_PERIOD].raw = round(self.config.arm_period_s * 1e6)
            sdo[p.IDX_CONSUMER_HEARTBEAT][1].raw = p.consumer_heartbeat_entry(
                self.config.master_node_id, round(self.config.drive_heartbeat_timeout_s * 1e3))
            self._map_pdos(link, drive)
            sdo[p.IDX_PRODUCER_HEARTBEAT].raw = round(self.config.heartbeat_period_s * 1e3)
            display = sdo[p.IDX_MODES_DISPLAY].raw
            if display != p.CST:
                raise BusFaultError(drive.name, f'modes of operation display 0x6061 = {display} '
                                    f'after writing 0x6060 = {p.CST} (CST)')
        except (SdoCommunicationError, SdoAbortedError) as exc:
            raise BusFaultError(drive.name, f'SDO configuration failed: {exc}') from exc

    def _map_pdos(self, link: _Link, drive: _Drive) -> None:
        node = drive.node
        plan = ((node.rpdo, 1, p.RPDO1_MAPPING), (node.tpdo, 1, p.TPDO1_MAPPING),
                (node.tpdo, 2, p.TPDO2_MAPPING))
        for pdos in (node.rpdo, node.tpdo):
            for pdo_map in pdos.map.values():
                pdo_map.clear()
                pdo_map.cob_id = pdo_map.predefined_cob_id
                pdo_map.enabled = False
                pdo_map.trans_type = None
        for pdos, number, mapping in plan:
            pdo_map = pdos.map[number]
            for index, subindex, _bits in mapping:
                pdo_map.add_variable(index, subindex)
            pdo_map.trans_type = p.TRANSMISSION_SYNCHRONOUS
            pdo_map.enabled = True
        for pdos in (node.rpdo, node.tpdo):
            for pdo_map in pdos.map.values():
                pdo_map.save()
                if pdo_map.enabled:
                    # save() subscribed canopen's own decoder; this backend decodes itself.
                    link.network.unsubscribe(pdo_map.cob_id, pdo_map.on_message)

    def _start_master_heartbeat(self, link: _Link) -> None:
        link.master_heartbeat = link.network.send_periodic(
            p.HEARTBEAT_BASE + self.config.master_node_id, [p.NMT_OPERATIONAL],
            self.config.master_heartbeat_period_s)

    def _wait_operational(self) -> None:
        deadline = time.monotonic() + self.config.enable_timeout_s
        while True:
            waiting = [d for d in self._drives if d.nmt_state != p.NMT_OPERATIONAL]
            if not waiting:
                return
            if time.monotonic() > deadline:
                names = ', '.join(
                    f'{d.name}: {p.NMT_STATE_NAMES.get(d.nmt_state, "no heartbeat")}'
                    for d in waiting)
                raise BusFaultError(waiting[0].name, f'not OPERATIONAL after NMT start within '
                                    f'{self.config.enable_timeout_s:g} s ({names})')
            time.sleep(0.002)

    def enable(self, fault_reset: bool = False) -> None:
        """Run arm cycles until every drive is in OPERATION ENABLED (torque 0 meanwhile).

        Args:
            fault_reset: Reset drives found in FAULT (controlword bit 7 edge);
                without it a drive in FAULT is an error.

        Raises:
            BusFaultError: If a drive is in FAULT (without ``fault_reset``) or
                not enabled within ``enable_timeout_s``.
        """
        for drive in self._drives:
            if fault_reset:
                drive.cia.request_fault_reset()
            drive.cia.request_enable()
        self._enabled = False
        with self._command_lock:
            self._command = (0,) * len(ARM_JOINTS)   # no command older than the enable
        deadline = time.monotonic() + self.config.enable_timeout_s
        next_s = time.monotonic()
        while True:
            self.step()
            if self._faults:
                raise BusFaultError(self._faults[0].device, self._faults[0].message())
            if all(d.cia.enabled for d in self._drives):
                self._enabled = True
                return
            for drive in self._drives:
                if drive.cia.faulted and not fault_reset:
                    raise BusFaultError(drive.name, f'drive in {drive.cia.state.name} '
                                        f'(statusword {drive.statusword:#06x}'
                                        f'{drive.emcy_detail()}); reset() to clear it')
            if time.monotonic() > deadline:
                late = [d for d in self._drives if not d.cia.enabled]
                names = ', '.join(f'{d.name}: {d.cia.state.name if d.cia.state else "silent"}'
                                  for d in late)
                raise BusFaultError(late[0].name, f'not OPERATION ENABLED within '
                                    f'{self.config.enable_timeout_s:g} s ({names})')
            next_s += self.config.arm_period_s
            time.sleep(max(0.0, next_s - time.monotonic()))

    # ------------------------------------------------------------------ cycle
    def step(self) -> None:
        """Run one arm cycle now: judge the last one, check faults, send RPDOs, then SYNC."""
        with self._step_lock:
            self._judge_feedback()
            self.check_watchdogs()
            command = self._command
            for link in self._links:
                if link.mode != _STOPPED:
                    self._send_rpdos(link, command)
            self._cycle += 1
            self._cycle_stamp_s = time.monotonic()
            for link in self._links:
                if link.mode != _STOPPED:
                    self._send_sync(link)
            self._sync_times.append(time.perf_counter())

    def _judge_feedback(self) -> None:
        if self._cycle == 0:
            return
        last = self._cycle
        if all(d.rx1_cycle == last and d.rx2_cycle == last for d in self._drives):
            self._feedback_complete += 1

    def _send_rpdos(self, link: _Link, command: tuple[int, ...]) -> None:
        pack = p.RPDO1_STRUCT.pack
        frames = []
        for drive in link.drives:
            if link.mode == _HOLD:
                cw, torque = CMD_QUICK_STOP, 0
            elif drive.statusword is None:
                cw, torque = CMD_DISABLE_VOLTAGE, 0
            else:
                try:
                    cw = drive.cia.step(drive.statusword)
                except ProtocolError:
                    cw = CMD_DISABLE_VOLTAGE
                torque = command[drive.index] if self._enabled else 0
            frames.append((drive.rpdo_cob, pack(cw, torque)))
        try:
            for cob_id, data in frames:
                link.network.send_message(cob_id, data)
        except (can.CanError, OSError) as exc:
            self._fault(link, None, 'send_failed', f'RPDO send failed: {exc}')

    def _send_sync(self, link: _Link) -> None:
        try:
            link.network.sync.transmit()
        except (can.CanError, OSError) as exc:
            self._fault(link, None, 'send_failed', f'SYNC send failed: {exc}')

    def check_watchdogs(self) -> None:
        """Check heartbeats, drive states and bus states; enter the safe mode on a fault.

        A heartbeat that looks overdue is judged again after one watchdog
        period: if this process itself stalled, fresh heartbeats may still be
        queued for the receive thread, and that is not a lost drive.
        """
        timeout = self.config.heartbeat_timeout_s
        now = time.monotonic()
        if any(d is not None and (d.last_heartbeat_s is None or now - d.last_heartbeat_s > timeout)
               for link in self._links if link.mode != _STOPPED for d in link.drives):
            time.sleep(self.config.watchdog_period_s)
            now = time.monotonic()
        for link in self._links:
            if link.mode == _STOPPED:
                continue
            if link.errors.kind is not None:
                self._fault(link, None, link.errors.kind, link.errors.detail)
                continue
            try:
                state = link.network.bus.state
            except (NotImplementedError, AttributeError, can.CanError):
                state = can.BusState.ACTIVE
            if state == can.BusState.PASSIVE:
                self._fault(link, None, 'error_passive', 'controller reports error passive')
                continue
            if state == can.BusState.ERROR:
                self._fault(link, None, 'bus_off', 'controller reports bus off')
                continue
            for drive in link.drives:
                if link.mode == _STOPPED:
                    break
                self._check_drive(link, drive, now, timeout)

    def _check_drive(self, link: _Link, drive: _Drive, now: float, timeout: float) -> None:
        last = drive.last_heartbeat_s
        if last is None or now - last > timeout:
            age = 'never' if last is None else f'{1e3 * (now - last):.1f} ms ago'
            self._fault(link, drive, 'heartbeat_lost',
                        f'last heartbeat {age} (timeout {1e3 * timeout:.0f} ms)',
                        latency_s=0.0 if last is None else now - last)
            return
        if drive.nmt_state != p.NMT_OPERATIONAL:
            state = p.NMT_STATE_NAMES.get(drive.nmt_state, str(drive.nmt_state))
            self._fault(link, drive, 'drive_state', f'NMT state {state} in its heartbeat')
            return
        if drive.statusword is None or link.mode != _RUNNING or not self._enabled:
            return  # during enable(), FAULT and the path to OPERATION ENABLED are its job
        missed = self._cycle - min(drive.rx1_cycle, drive.rx2_cycle)
        if missed > self._stale_cycles:
            self._fault(link, drive, 'feedback_lost', f'no TPDO1/TPDO2 for {missed} cycles '
                        f'(limit {self._stale_cycles}) while its heartbeat continues')
            return
        try:
            state = decode_statusword(drive.statusword)
        except ProtocolError as exc:
            self._fault(link, drive, 'drive_state', str(exc))
            return
        if state in (PowerState.FAULT, PowerState.FAULT_REACTION_ACTIVE):
            self._fault(link, drive, 'drive_fault', f'{state.name} (statusword '
                        f'{drive.statusword:#06x}{drive.emcy_detail()})')
        elif state is not PowerState.OPERATION_ENABLED:
            self._fault(link, drive, 'drive_state', f'left OPERATION_ENABLED for {state.name} '
                        f'(statusword {drive.statusword:#06x}{drive.emcy_detail()})')

    def _fault(self, link: _Link, drive: _Drive | None, kind: str, detail: str,
               latency_s: float = 0.0) -> None:
        """Record a fault and put the arm in its safe mode; the faulted bus goes silent."""
        device = drive.name if drive is not None else f'bus {link.config.channel}'
        record = FaultRecord(device=device, bus=link.config.channel, kind=kind, detail=detail,
                             stamp_s=time.monotonic(), latency_s=latency_s)
        with self._fault_lock:
            self._faults.append(record)
        logger.error('arm bus fault: %s', record.message())
        with self._command_lock:
            self._command = (0,) * len(ARM_JOINTS)
        for other in self._links:
            if other.mode == _RUNNING:
                other.mode = _HOLD
                for d in other.drives:
                    d.cia.request_quick_stop()
        self._quick_stop_burst(link)
        link.mode = _STOPPED
        if link.master_heartbeat is not None:
            link.master_heartbeat.stop()
            link.master_heartbeat = None

    def _quick_stop_burst(self, link: _Link) -> None:
        """Send quick stop (torque 0) to every drive of ``link`` and a SYNC, best effort."""
        data = p.RPDO1_STRUCT.pack(CMD_QUICK_STOP, 0)
        try:
            for drive in link.drives:
                link.network.send_message(drive.rpdo_cob, data)
            link.network.sync.transmit()
        except (can.CanError, OSError) as exc:
            logger.error('quick stop on bus %s not sent: %s', link.config.channel, exc)

    # ------------------------------------------------------------------ thread
    def start(self) -> None:
        """Open the buses, enable the drives and start the cycle thread.

        Raises:
            BusFaultError, ConfigError: As :meth:`open` and :meth:`enable`.
        """
        self.open()
        try:
            self.enable()
        except BaseException:
            self._close_links()
            raise
        self._start_thread()

    def _start_thread(self) -> None:
        self._stop_event.clear()
        self._thread = threading.Thread(target=self._run, name='can-arm-cycle', daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            self._loop()
        except Exception as exc:  # any failure here must still end in the safe mode
            logger.exception('arm cycle thread failed')
            with self._step_lock:
                for link in self._links:
                    if link.mode != _STOPPED:
                        self._fault(link, None, 'internal_error', f'cycle thread failed: {exc!r}')

    def _loop(self) -> None:
        period = self.config.arm_period_s
        watchdog = self.config.watchdog_period_s
        next_cycle = time.monotonic()
        while not self._stop_event.is_set():
            now = time.monotonic()
            if now >= next_cycle:
                self.step()
                next_cycle += period
                if now - next_cycle > period:
                    self._overruns += 1
                    next_cycle = now + period
            else:
                with self._step_lock:
                    self.check_watchdogs()
            wake = min(next_cycle, time.monotonic() + watchdog)
            self._stop_event.wait(max(0.0, wake - time.monotonic()))

    def _stop_thread(self) -> None:
        if self._thread is not None:
            self._stop_event.set()
            self._thread.join(timeout=5.0)
            self._thread = None

    def stop(self) -> None:
        """Quick-stop every drive (safe mode), stop the cycle and close the buses."""
        self._stop_thread()
        for link in self._links:
            if link.mode != _STOPPED:
                self._quick_stop_burst(link)
        self._close_links()
        self._enabled = False

    def _close_links(self) -> None:
        for link in self._links:
            if link.master_heartbeat is not None:
                link.master_heartbeat.stop()
                link.master_heartbeat = None
            try:
                link.network.disconnect()
            except (can.CanError, OSError) as exc:
                logger.warning('closing bus %s: %s', link.config.channel, exc)
        self._links = []
        self._drives = [None] * len(ARM_JOINTS)

    def reset(self) -> None:
        """Clear the faults and bring the arm up again, resetting drive faults.

        The torque command restarts at zero: write the holding torque right
        after this returns.

        Raises:
            BusFaultError, ConfigError: As :meth:`start`.
        """
        self._stop_thread()
        self._close_links()
        with self._fault_lock:
            self._faults = []
        with self._command_lock:
            self._command = (0,) * len(ARM_JOINTS)
        self.open()
        try:
            self.enable(fault_reset=True)
        except BaseException:
            self._close_links()
            raise
        self._start_thread()

    # ------------------------------------------------------------------ API
    def write(self, torques_nm) -> None:
        """Set the joint torque command (sent at the next arm cycle), Nm.

        Torques are clipped to ±``torque_limit_nm`` of each joint before they
        are encoded. A command with a wrong shape or a non-finite entry is
        refused and the command becomes zero torque.

        Args:
            torques_nm: Shape (6,) in ARM_JOINTS order, or a mapping from
                each of the six joint names to its torque.

        Raises:
            BusFaultError: While the arm is in its safe mode (until :meth:`reset`).
            ShapeError, NonFiniteError: On a bad command (zero torque is then commanded).
            ConfigError: On a mapping whose keys are not the six arm joints.
        """
        if self._faults:
            first = self._faults[0]
            raise BusFaultError(first.device, f'{first.message()}; arm in safe mode until '
                                f'reset()')
        try:
            if isinstance(torques_nm, Mapping):
                if set(torques_nm) != set(ARM_JOINTS):
                    raise ConfigError(f'torque command must name exactly the joints '
                                      f'{ARM_JOINTS}, got {sorted(torques_nm)}')
                torques_nm = [torques_nm[name] for name in ARM_JOINTS]
            tau = check_vector('torques_nm', torques_nm, len(ARM_JOINTS))
        except (ValueError, TypeError):
            with self._command_lock:
                self._command = (0,) * len(ARM_JOINTS)
            raise
        tau = np.clip(tau, -self._limits_nm, self._limits_nm)
        # Rounding to per mille must not step over the limit: clamp to 0x6072 as well.
        command = tuple(max(-m, min(m, p.torque_to_permille(float(t), r)))
                        for t, r, m in zip(tau, self._rated_nm, self._max_permille, strict=True))
        with self._command_lock:
            self._command = command
            self._writes += 1

    def read(self) -> ArmStates:
        """Return the latest feedback in SI units, the drive states and the faults."""
        position, velocity, effort, states = [], [], [], []
        for k, drive in enumerate(self._drives):
            cfg = self.config.drives[k]
            if drive is None:
                position.append(0.0)
                velocity.append(0.0)
                effort.append(0.0)
                states.append('unknown')
                continue
            position.append(p.counts_to_rad(drive.position_counts, cfg.counts_per_rev))
            velocity.append(p.counts_to_rad(drive.velocity_counts, cfg.counts_per_rev))
            effort.append(p.permille_to_torque(drive.torque_permille, cfg.rated_torque_nm))
            states.append(drive.cia.state.name if drive.cia.state else 'unknown')
        with self._fault_lock:
            faults = tuple(self._faults)
        return ArmStates(stamp_s=self._cycle_stamp_s, position_rad=position,
                         velocity_rad_s=velocity, effort_nm=effort, drive_states=tuple(states),
                         faults=faults, safe_mode=bool(faults))

    @property
    def faults(self) -> tuple[FaultRecord, ...]:
        """Faults detected since the last reset, oldest first."""
        with self._fault_lock:
            return tuple(self._faults)

    @property
    def enabled(self) -> bool:
        """True once every drive reached OPERATION ENABLED and no fault occurred since."""
        return self._enabled and not self._faults

    def stats(self) -> CycleStats:
        """Return the cycle counters."""
        times = np.array(self._sync_times)
        intervals = np.diff(times) if times.size > 1 else np.zeros(0)
        intervals.flags.writeable = False
        return CycleStats(cycles=self._cycle, feedback_complete=self._feedback_complete,
                          commands_written=self._writes, overruns=self._overruns,
                          sync_intervals_s=intervals)
