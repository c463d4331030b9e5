"""Emulated CANopen CiA 402 arm drives on a python-can bus, for the arm bus tests.

Each :class:`EmulatedDrive` is a canopen ``LocalNode`` (object dictionary
from :func:`rover_wbc.hardware.can_arm.protocol.build_object_dictionary`,
SDO server, NMT slave with heartbeat producer) plus what ``LocalNode`` lacks:

* NMT: PDOs are only exchanged in OPERATIONAL; a reset re-boots (boot-up
  frame, PRE-OPERATIONAL).
* PDOs: on entering OPERATIONAL the drive compiles the communication and
  mapping parameters the master wrote (0x1400/0x1600, 0x1800/0x1A00);
  synchronous RPDOs are copied into the dictionary at the next SYNC,
  synchronous TPDOs are sent on SYNC from the current values.
* CiA 402: the drive-side power state machine driven by the controlword,
  statusword, modes of operation and its display (0x6060 / 0x6061, only
  supported modes are accepted), quick stop with a damping hold.
* A joint: ``J dv/dt = tau - b v`` integrated over the cycle period 0x1006
  at every SYNC; in OPERATION ENABLED (CST) tau is the target torque clipped
  to 0x6072; in QUICK STOP ACTIVE tau = -d v (damping hold); otherwise 0.
* The consumer heartbeat 0x1016 of the master with the abort-connection
  reaction 0x6007 (3: quick stop).
* Fault injection: :meth:`EmulatedDrive.stop_heartbeat`,
  :meth:`EmulatedDrive.mute_tpdos`, :meth:`EmulatedDrive.vanish`,
  :meth:`EmulatedDrive.inject_fault` (with EMCY), and error frames on the
  bus (:meth:`EmulatedBus.send_error_frame`).

An :class:`EmulatedBus` owns one python-can bus object (a separate bus on the
same ``virtual`` channel as the master's, so frames pass between two bus
objects as on a wire) with its canopen network and notifier thread.
"""

from __future__ import annotations

from collections import deque
import struct
import threading
import time

import can
import canopen
from canopen.objectdictionary import datatypes as dt

from rover_wbc.hardware.can_arm import protocol as p
from rover_wbc.hardware.cia402 import STATUSWORD_OF, SW_REMOTE, SW_VOLTAGE_ENABLED, PowerState
from rover_wbc.names import ARM_JOINTS

_STRUCT_CHAR = {dt.INTEGER8: 'b', dt.UNSIGNED8: 'B', dt.INTEGER16: 'h', dt.UNSIGNED16: 'H',
                dt.INTEGER32: 'i', dt.UNSIGNED32: 'I'}
_VOLTAGE_STATES = (PowerState.READY_TO_SWITCH_ON, PowerState.SWITCHED_ON,
                   PowerState.OPERATION_ENABLED, PowerState.QUICK_STOP_ACTIVE,
                   PowerState.FAULT_REACTION_ACTIVE, PowerState.FAULT)
_DYNAMIC = (p.IDX_STATUSWORD, p.IDX_POSITION_ACTUAL, p.IDX_VELOCITY_ACTUAL, p.IDX_TORQUE_ACTUAL,
            p.IDX_MODES_DISPLAY, p.IDX_CONTROLWORD, p.IDX_TARGET_TORQUE)


class _Pdo:
    """A compiled PDO: COB-ID, transmission type and codec of its mapped objects."""

    def __init__(self, cob_id: int, trans_type: int, entries: list[tuple[int, int]],
                 codec: struct.Struct) -> None:
        self.cob_id = cob_id
        self.trans_type = trans_type
        self.entries = entries
        self.codec = codec
        self.pending: tuple | None = None
        self.sync_count = 0


class EmulatedDrive:
    """One emulated CiA 402 drive with a single rigid joint behind it.

    Args:
        node_id: CANopen node id.
        rated_torque_nm: Rated torque (0x6076 default), Nm.
        counts_per_rev: Encoder counts per joint revolution.
        inertia_kgm2: Joint inertia J, kg m^2.
        friction_nms: Viscous friction b, N m s / rad.
        hold_damping_nms: Damping d of the quick-stop hold, N m s / rad.
        supported_modes: 0x6502 supported drive modes.
    """

    def __init__(self, node_id: int, rated_torque_nm: float, counts_per_rev: int = 1 << 20,
                 inertia_kgm2: float = 0.05, friction_nms: float = 0.0,
                 hold_damping_nms: float = 5.0,
                 supported_modes: int = p.SUPPORTED_MODE_CST_BIT) -> None:
        """Create the node; attach it with :meth:`EmulatedBus.add`."""
        self.node_id = node_id
        self.rated_torque_nm = rated_torque_nm
        self.counts_per_rev = counts_per_rev
        self.inertia = inertia_kgm2
        self.friction = friction_nms
        self.hold_damping = hold_damping_nms
        self.od = p.build_object_dictionary(node_id, rated_torque_nm, supported_modes)
        self.node = canopen.LocalNode(node_id, self.od)
        self.node.add_read_callback(self._on_read)
        self.node.add_write_callback(self._on_write)
        self.lock = threading.RLock()
        self.network: canopen.Network | None = None
        self.state = PowerState.NOT_READY_TO_SWITCH_ON
        self.mode_display = 0
        self.controlword = 0
        self.target_torque = 0
        self.position_rad = 0.0
        self.velocity_rad_s = 0.0
        self.torque_nm = 0.0
        self.silent = False
        self.rpdos: dict[int, _Pdo] = {}
        self.tpdos: list[_Pdo] = []
        self.sync_count = 0
        self.rpdo_count = 0
        self.received_torques: deque[int] = deque(maxlen=100_000)
        self.applied_torques_nm: deque[float] = deque(maxlen=100_000)
        self.last_master_heartbeat_s: float | None = None
        self.abort_connections = 0
        self.heartbeats_sent_until_s: float | None = None
        self.last_step: tuple[PowerState, float, float] | None = None

    # ------------------------------------------------------------------ wiring
    def attach(self, network: canopen.Network) -> None:
        """Add the node to ``network`` and subscribe SYNC, NMT and master heartbeat."""
        self.network = network
        network.add_node(self.node)
        network.subscribe(p.SYNC_COB_ID, self._on_sync)
        network.subscribe(p.NMT_COB_ID, self._on_nmt)

    def watch_master(self, master_node_id: int) -> None:
        """Consume the master's heartbeat (bookkeeping of 0x1016)."""
        self.network.subscribe(p.HEARTBEAT_BASE + master_node_id, self._on_master_heartbeat)

    def boot(self) -> None:
        """Power on: boot-up frame, PRE-OPERATIONAL, CiA 402 SWITCH ON DISABLED."""
        with self.lock:
            self.state = PowerState.SWITCH_ON_DISABLED
            self.node.nmt.send_command(0x81)   # INITIALISING: sends the boot-up frame
            self.node.nmt.send_command(0x80)   # PRE-OPERATIONAL: heartbeat from 0x1017

    @property
    def nmt_state(self) -> str:
        """NMT state name of the node."""
        return self.node.nmt.state

    @property
    def statusword(self) -> int:
        """Current statusword (0x6041)."""
        word = STATUSWORD_OF[self.state] | SW_REMOTE
        if self.state in _VOLTAGE_STATES:
            word |= SW_VOLTAGE_ENABLED
        return word

    def param(self, index: int, subindex: int = 0) -> int:
        """Return a configuration value (written by the master or the default)."""
        obj = self.od[index]
        var = obj if subindex == 0 and not hasattr(obj, 'subindices') else obj[subindex]
        try:
            return var.decode_raw(self.node.data_store[index][subindex])
        except KeyError:
            return var.default

    # ------------------------------------------------------------------ SDO hooks
    def _dynamic_value(self, index: int) -> int:
        if index == p.IDX_STATUSWORD:
            return self.statusword
        if index == p.IDX_POSITION_ACTUAL:
            return p.rad_to_counts(self.position_rad, self.counts_per_rev)
        if index == p.IDX_VELOCITY_ACTUAL:
            return p.rad_to_counts(self.velocity_rad_s, self.counts_per_rev)
        if index == p.IDX_TORQUE_ACTUAL:
            return p.torque_to_permille(self.torque_nm, self.rated_torque_nm)
        if index == p.IDX_MODES_DISPLAY:
            return self.mode_display
        if index == p.IDX_CONTROLWORD:
            return self.controlword
        return self.target_torque

    def _on_read(self, index: int, subindex: int, od) -> int | None:
        if index in _DYNAMIC:
            with self.lock:
                return self._dynamic_value(index)
        return None

    def _on_write(self, index: int, subindex: int, od, data: bytes) -> None:
        value = od.decode_raw(data)
        with self.lock:
            if index == p.IDX_MODES_OF_OPERATION:
                bit = 1 << (value - 1) if value > 0 else 0
                if bit & self.param(p.IDX_SUPPORTED_MODES):
                    self.mode_display = value
            elif index == p.IDX_CONTROLWORD:
                self._step_state(value)
            elif index == p.IDX_TARGET_TORQUE:
                self.target_torque = value

    # ------------------------------------------------------------------ NMT, PDO
    def _on_nmt(self, can_id: int, data: bytearray, timestamp: float) -> None:
        if self.silent or len(data) < 2 or data[1] not in (0, self.node_id):
            return
        # LocalNode's NmtSlave (subscribed first) has already changed the state.
        state = self.node.nmt.state
        if state == 'INITIALISING':
            self.boot()
        elif state == 'OPERATIONAL':
            self._compile_pdos()

    def _compile_pdos(self) -> None:
        rpdos, tpdos = {}, []
        for com_base, map_base, is_rx in ((0x1400, 0x1600, True), (0x1800, 0x1A00, False)):
            for k in range(4):
                cob = self.param(com_base + k, 1)
                if cob & (1 << 31):
                    continue
                trans = self.param(com_base + k, 2)
                entries, chars = [], '<'
                for sub in range(1, self.param(map_base + k, 0) + 1):
                    entry = self.param(map_base + k, sub)
                    index, subindex = entry >> 16, (entry >> 8) & 0xFF
                    obj = self.od[index]
                    var = obj if subindex == 0 else obj[subindex]
                    entries.append((index, subindex))
                    chars += _STRUCT_CHAR[var.data_type]
                pdo = _Pdo(cob & 0x7FF, trans, entries, struct.Struct(chars))
                if is_rx:
                    rpdos[pdo.cob_id] = pdo
                    self.network.subscribe(pdo.cob_id, self._on_rpdo)
                else:
                    tpdos.append(pdo)
        with self.lock:
            self.rpdos, self.tpdos = rpdos, tpdos

    def _on_rpdo(self, can_id: int, data: bytearray, timestamp: float) -> None:
        if self.silent or self.node.nmt.state != 'OPERATIONAL':
            return
        pdo = self.rpdos.get(can_id)
        if pdo is None or len(data) != pdo.codec.size:
            return
        values = pdo.codec.unpack(data)
        with self.lock:
            self.rpdo_count += 1
            if 1 <= pdo.trans_type <= 240:
                pdo.pending = values
            else:
                self._apply(pdo, values)

    def _apply(self, pdo: _Pdo, values: tuple) -> None:
        for (index, _sub), value in zip(pdo.entries, values):
            if index == p.IDX_CONTROLWORD:
                self._step_state(value)
            elif index == p.IDX_TARGET_TORQUE:
                self.target_torque = value
                self.received_torques.append(value)

    def _on_sync(self, can_id: int, data: bytearray, timestamp: float) -> None:
        if self.silent or self.node.nmt.state != 'OPERATIONAL':
            return
        frames = []
        with self.lock:
            self.sync_count += 1
            for pdo in self.rpdos.values():
                if pdo.pending is not None:
                    self._apply(pdo, pdo.pending)
                    pdo.pending = None
            if self.state is PowerState.FAULT_REACTION_ACTIVE:
                self.state = PowerState.FAULT
            self._integrate()
            for pdo in self.tpdos:
                if not 1 <= pdo.trans_type <= 240:
                    continue
                pdo.sync_count += 1
                if pdo.sync_count % pdo.trans_type:
                    continue
                values = [self._dynamic_value(i) if i in _DYNAMIC else self.param(i, s)
                          for i, s in pdo.entries]
                frames.append((pdo.cob_id, pdo.codec.pack(*values)))
        for cob_id, payload in frames:
            self.network.send_message(cob_id, payload)

    # ------------------------------------------------------------------ CiA 402
    def _step_state(self, cw: int) -> None:
        """Apply a controlword to the power state machine (CiA 402 Fig. 46)."""
        s = self.state
        rising_reset = cw & 0x80 and not self.controlword & 0x80
        self.controlword = cw
        quick_stop = cw & 0x06 == 0x02
        disable_voltage = not cw & 0x02
        shutdown = cw & 0x87 == 0x06
        switch_on = cw & 0x8F == 0x07
        enable_op = cw & 0x8F == 0x0F
        option = self.param(p.IDX_QUICK_STOP_OPTION)
        if s is PowerState.FAULT:
            if rising_reset:
                self.state = PowerState.SWITCH_ON_DISABLED
        elif s is PowerState.SWITCH_ON_DISABLED:
            if shutdown:
                self.state = PowerState.READY_TO_SWITCH_ON
        elif s in (PowerState.READY_TO_SWITCH_ON, PowerState.SWITCHED_ON):
            if quick_stop or disable_voltage:
                self.state = PowerState.SWITCH_ON_DISABLED
            elif shutdown:
                self.state = PowerState.READY_TO_SWITCH_ON
            elif switch_on or (enable_op and s is PowerState.READY_TO_SWITCH_ON):
                self.state = PowerState.SWITCHED_ON
            elif enable_op:
                self.state = PowerState.OPERATION_ENABLED
        elif s is PowerState.OPERATION_ENABLED:
            if quick_stop:
                self.state = (PowerState.QUICK_STOP_ACTIVE if 5 <= option <= 8
                              else PowerState.SWITCH_ON_DISABLED)
            elif disable_voltage:
                self.state = PowerState.SWITCH_ON_DISABLED
            elif shutdown:
                self.state = PowerState.READY_TO_SWITCH_ON
            elif switch_on:
                self.state = PowerState.SWITCHED_ON
        elif s is PowerState.QUICK_STOP_ACTIVE:
            if disable_voltage:
                self.state = PowerState.SWITCH_ON_DISABLED
            elif enable_op:
                self.state = PowerState.OPERATION_ENABLED

    def _integrate(self) -> None:
        dt_s = self.param(p.IDX_CYCLE_PERIOD) * 1e-6 or 0.001
        max_nm = self.param(p.IDX_MAX_TORQUE) * self.rated_torque_nm / 1000.0
        if self.state is PowerState.OPERATION_ENABLED and self.mode_display == p.CST:
            tau = self.target_torque * self.rated_torque_nm / 1000.0
        elif self.state is PowerState.QUICK_STOP_ACTIVE:
            tau = -self.hold_damping * self.velocity_rad_s
        else:
            tau = 0.0
        tau = max(-max_nm, min(max_nm, tau))
        self.last_step = (self.state, tau, self.velocity_rad_s)
        self.torque_nm = tau
        self.applied_torques_nm.append(tau)
        accel = (tau - self.friction * self.velocity_rad_s) / self.inertia
        self.velocity_rad_s += accel * dt_s
        self.position_rad += self.velocity_rad_s * dt_s

    # ------------------------------------------------------------------ heartbeat
    def _on_master_heartbeat(self, can_id: int, data: bytearray, timestamp: float) -> None:
        self.last_master_heartbeat_s = time.monotonic()

    def check_master(self, now_s: float) -> None:
        """Abort-connection reaction (0x6007) if the master's heartbeat is overdue (0x1016)."""
        entry = self.param(p.IDX_CONSUMER_HEARTBEAT, 1)
        timeout_s = (entry & 0xFFFF) * 1e-3
        last = self.last_master_heartbeat_s
        if self.silent or not timeout_s or last is None or now_s - last <= timeout_s:
            return
        with self.lock:
            self.last_master_heartbeat_s = None   # monitoring restarts with the next heartbeat
            if self.state is not PowerState.OPERATION_ENABLED:
                return
            self.abort_connections += 1
            option = self.param(p.IDX_ABORT_CONNECTION)
            if option == 1:
                self.state = PowerState.FAULT_REACTION_ACTIVE
            elif option == 2:
                self.state = PowerState.SWITCH_ON_DISABLED
            elif option == 3:
                self.state = PowerState.QUICK_STOP_ACTIVE

    # ------------------------------------------------------------------ faults
    def stop_heartbeat(self) -> None:
        """Stop the heartbeat producer (the drive otherwise keeps working)."""
        self.heartbeats_sent_until_s = time.monotonic()
        self.node.nmt.stop_heartbeat()

    def mute_tpdos(self) -> None:
        """Stop sending TPDOs (broken PDO configuration); heartbeat and SDO continue."""
        with self.lock:
            self.tpdos = []

    def vanish(self) -> None:
        """Stop answering anything (cable cut, power loss)."""
        self.silent = True
        self.stop_heartbeat()
        self.network.unsubscribe(self.node.sdo.rx_cobid, self.node.sdo.on_request)

    def inject_fault(self, error_code: int = 0x2310) -> None:
        """Enter FAULT REACTION ACTIVE (FAULT at the next SYNC) and send an EMCY."""
        with self.lock:
            self.state = PowerState.FAULT_REACTION_ACTIVE
        self.node.emcy.send(error_code, 0x01)


class EmulatedBus:
    """Emulated drives on one CAN bus (a separate python-can bus object on ``channel``).

    Args:
        channel: python-can channel (the master uses the same one).
        drives: The drives on this bus.
        interface: python-can interface (``virtual`` for in-process tests).
        master_node_id: Node id of the master whose heartbeat the drives consume.
    """

    def __init__(self, channel: str, drives: list[EmulatedDrive], interface: str = 'virtual',
                 master_node_id: int = 127) -> None:
        """Open the bus, attach and power on the drives, start the consumer monitor."""
        self.channel = channel
        self.bus = can.Bus(interface=interface, channel=channel)
        self.network = canopen.Network(self.bus)
        self.network.NOTIFIER_CYCLE = 0.05
        self.network.connect()
        self.drives = list(drives)
        for drive in self.drives:
            drive.attach(self.network)
            drive.watch_master(master_node_id)
        for drive in self.drives:
            drive.boot()
        self._stop = threading.Event()
        self._monitor = threading.Thread(target=self._watch, name=f'emu-{channel}', daemon=True)
        self._monitor.start()

    def _watch(self) -> None:
        while not self._stop.wait(0.002):
            now = time.monotonic()
            for drive in self.drives:
                drive.check_master(now)

    def drive(self, node_id: int) -> EmulatedDrive:
        """Return the drive with ``node_id``."""
        return next(d for d in self.drives if d.node_id == node_id)

    def send_error_frame(self, kind: str) -> None:
        """Send a SocketCAN-style error frame: ``'bus_off'`` or ``'error_passive'``."""
        if kind == 'bus_off':
            msg = can.Message(arbitration_id=0x040, is_error_frame=True, data=bytes(8),
                              is_extended_id=False)
        else:
            msg = can.Message(arbitration_id=0x004, is_error_frame=True,
                              data=bytes([0, 0x30, 0, 0, 0, 0, 0, 0]), is_extended_id=False)
        self.bus.send(msg)

    def close(self) -> None:
        """Stop the monitor, the heartbeats and the bus."""
        self._stop.set()
        self._monitor.join(timeout=1.0)
        for drive in self.drives:
            drive.node.nmt.stop_heartbeat()
        self.network.disconnect()


def emulated_arm(channels: dict[str, list[tuple[int, float]]], master_node_id: int = 127,
                 **drive_kwargs) -> list[EmulatedBus]:
    """Build emulated buses: ``{channel: [(node_id, rated_torque_nm), ...]}``."""
    return [EmulatedBus(channel, [EmulatedDrive(node_id, rated, **drive_kwargs)
                                  for node_id, rated in nodes], master_node_id=master_node_id)
            for channel, nodes in channels.items()]



def arm_config_data(channels: dict[str, tuple[str, ...]] | None = None,
                    interface: str = 'virtual', **overrides) -> dict:
    """Return an ``arm_can`` mapping (as in config/arm_can.yaml) for the tests.

    Args:
        channels: ``{channel: joint names}``; default one bus ``can0`` with all joints.
        interface: python-can interface.
        **overrides: Further top-level keys (``arm_rate_hz``...).
    """
    channels = channels or {'can0': ARM_JOINTS}
    joints = {name: {'node_id': k + 1, 'torque_limit_nm': 30.5 if k < 3 else 6.8,
                     'rated_torque_nm': 12.0 if k < 3 else 3.6, 'counts_per_rev': 1 << 20}
              for k, name in enumerate(ARM_JOINTS)}
    data = {'interface': interface, 'arm_rate_hz': 100.0,
            'buses': [{'channel': ch, 'bitrate': 1_000_000, 'joints': list(names)}
                      for ch, names in channels.items()],
            'joints': joints}
    data.update(overrides)
    return data
