"""EtherCAT master for the rover's eight CiA 402 wheel-module drives, on pysoem.

Usage (one thread; call ``read`` then ``write`` once per cycle, e.g. at 1 kHz)::

    master = EtherCatMaster(load_bus_config('config/ethercat_bus.yaml'))
    master.open()                       # INIT → PRE-OP → SAFE-OP → OP, drives enabled
    while running:
        states = master.read()          # one bus cycle: outputs out, inputs in
        if states.fault:                # BusFault(device, reason, cycle)
            ...                         # diagnostics ERROR naming states.fault.device
        else:
            master.write(steer_rad, WheelMode.TORQUE, wheel_nm)
    master.close()

``read`` sends what the previous ``write`` staged (so a command takes effect
one cycle after it is written) and returns :class:`DriveStates` in SI units.
``write`` checks, limits and stages the next command; it raises
:class:`BusFaultError` (with the faulty device's name) while the bus is in
its fault state. Safety behaviour (docs/hardware_ethercat.md):

* Working counter checked every cycle; ``wkc_error_cycles`` consecutive
  wrong cycles make a bus fault naming the slave(s) that stopped answering.
* A drive in FAULT (or one that leaves OPERATION_ENABLED by itself) makes a
  bus fault naming that drive, with its 0x603F error code, in the cycle its
  statusword arrives.
* In the fault state every drive gets the safe image and nothing else until
  :meth:`reset_fault`: steering holds the position measured when the fault
  arose, wheels get zero torque (CST) or zero rate (CSV); the faulted drive
  gets "disable voltage". ``write`` refuses commands.
* :meth:`quick_stop` latches the same safe targets without a fault, until
  :meth:`resume`.
* Limits (position range, rate, velocity, torque) are applied to every value
  before it is packed into the process image.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from rover_wbc.exceptions import (
    BusFaultError,
    ConfigError,
    InfeasibleError,
    ProtocolError,
    check_vector,
)
from rover_wbc.hardware.cia402 import CMD_DISABLE_VOLTAGE, PowerState
from rover_wbc.hardware.ethercat.bus_config import BusConfig
from rover_wbc.hardware.ethercat.drive_channel import DriveChannel
from rover_wbc.hardware.ethercat.drive_states import (
    JOINT_ORDER,
    BusFault,
    CommandReport,
    DriveStates,
    DriveStatus,
    WheelMode,
)
from rover_wbc.hardware.ethercat.wheel_backend import WheelBackend

_LOG = logging.getLogger(__name__)

INIT_STATE, PREOP_STATE, SAFEOP_STATE, OP_STATE, STATE_ACK = 0x01, 0x02, 0x04, 0x08, 0x10
AL_CHECK_CYCLES = 100
"""Every this many cycles the AL state of all slaves is read (one extra frame)."""
_STATE_NAMES = {0: 'NONE (not answering)', 1: 'INIT', 2: 'PRE-OP', 3: 'BOOT', 4: 'SAFE-OP',
                8: 'OP'}


def _state_name(state: int) -> str:
    base = _STATE_NAMES.get(state & 0x0F, f'{state & 0x0F:#x}')
    return base + (' + ERROR' if state & 0x10 else '')


class EtherCatMaster(WheelBackend):
    """Bring-up, cyclic exchange and safety of the wheel-module EtherCAT bus.

    Attributes:
        config: The bus configuration.
        dc_active: True if distributed clocks were configured at bring-up.
        cycle: Number of bus cycles since bring-up.
    """

    def __init__(self, config: BusConfig, *, pysoem_module=None) -> None:
        """Prepare a master for ``config``; nothing touches the bus before :meth:`open`.

        Args:
            config: Validated bus configuration.
            pysoem_module: The pysoem module (or a stand-in with its API); the
                real pysoem by default.
        """
        if not isinstance(config, BusConfig):
            raise ConfigError(f'config must be a BusConfig, got {type(config).__name__}')
        if pysoem_module is None:
            import pysoem as pysoem_module
        self.config = config
        self._soem = pysoem_module
        self._m = None
        modes = {s.mode for s in config.wheels}
        if len(modes) != 1:
            raise ConfigError(f'all four wheel drives must start in the same mode, got '
                              f'{sorted(int(m) for m in modes)}')
        self._is_open = False
        self._reset_state()

    def _reset_state(self) -> None:
        """Forget everything learnt from the bus (before a bring-up)."""
        config = self.config
        self._by_position = {}          # bus index (0-based) -> DriveChannel
        self._channels = {s.name: DriveChannel(s, config.cycle_period_s) for s in config.slaves}
        self._order = [self._channels[n] for n in JOINT_ORDER]
        self._steer = self._order[:4]
        self._wheels = self._order[4:]
        self._wheel_mode = WheelMode.parse(config.wheels[0].mode)
        self._mode_switch_deadline = None
        self._fault = None
        self._quick_stop = False
        self._wkc_errors = 0
        self._expected_wkc = 0
        self._last_wkc = 0
        self._last_stamp = 0.0
        self._operational = False
        self._next_tick = None
        self.dc_active = False
        self.cycle = 0
        self._last_states = None
        self._resetting = False

    # ------------------------------------------------------------------ properties ---------
    @property
    def fault(self) -> BusFault | None:
        """The current bus fault, or None."""
        return self._fault

    @property
    def quick_stop_active(self) -> bool:
        """True while a quick stop is latched."""
        return self._quick_stop

    @property
    def wheel_mode(self) -> WheelMode:
        """The wheel mode requested (see DriveStates.mode_switch_pending for its confirmation)."""
        return self._wheel_mode

    @property
    def last_states(self) -> DriveStates | None:
        """The states of the latest :meth:`read` (None before the first); no bus access."""
        return self._last_states

    @property
    def expected_wkc(self) -> int:
        """Working counter a good cycle returns."""
        return self._expected_wkc

    # ------------------------------------------------------------------ bring-up -----------
    def open(self) -> None:
        """Bring the bus to OP and every drive to OPERATION_ENABLED.

        Sequence: open the interface; enumerate slaves (INIT → PRE-OP) and
        check count and identity against the configuration; write the
        start-up SDOs; map the PDOs from the slaves' SII/CoE description and
        check their sizes; configure distributed clocks (SYNC0 at the cycle
        period) if enabled and offered; SAFE-OP; cyclic exchange; OP; CiA 402
        state machine of every drive to OPERATION_ENABLED (a drive found in
        FAULT gets fault resets), with steering targets at the measured
        positions and zero wheel targets.

        Raises:
            BusFaultError: Naming the interface or slave that failed a step;
                the master is closed again.
        """
        if self._is_open:
            return
        self._reset_state()
        iface = self.config.interface
        m = self._soem.Master()
        try:
            m.open(iface)
        except (ConnectionError, OSError) as exc:
            raise BusFaultError(iface, f'cannot open the network interface: {exc} (no such '
                                'interface, or neither root nor CAP_NET_RAW + CAP_NET_ADMIN)'
                                ) from exc
        self._m = m
        self._is_open = True
        try:
            self._bring_up()
        except BaseException:
            self._close_quietly()
            raise

    def _bring_up(self) -> None:
        cfg = self.config
        m = self._m
        n = m.config_init(release_gil=True)
        if n <= 0:
            raise BusFaultError(cfg.interface, 'no EtherCAT slave answered')
        self._assign_slaves(n)
        self._check_state(PREOP_STATE, 'PRE-OP')
        for k, ch in self._by_position.items():
            for sdo in ch.config.startup_sdos:
                try:
                    self._mailbox(m.slaves[k].sdo_write, sdo.index, sdo.subindex, sdo.encode())
                except Exception as exc:  # pysoem raises several unrelated types here
                    raise BusFaultError(ch.config.name, f'start-up SDO {sdo.index:#06x}:'
                                        f'{sdo.subindex} = {sdo.value} failed: {exc}') from exc
        try:
            m.config_map()
        except Exception as exc:  # pysoem.ConfigMapError and friends
            raise BusFaultError(cfg.interface, f'PDO mapping failed: {exc}') from exc
        for k, ch in self._by_position.items():
            s = m.slaves[k]
            n_out, n_in = len(s.output), len(s.input)
            if (n_out, n_in) != (ch.rx_size, ch.tx_size):
                raise BusFaultError(ch.config.name, f'PDO map mismatch: slave maps {n_out} output '
                                    f'and {n_in} input bytes, configuration expects '
                                    f'{ch.rx_size} and {ch.tx_size}')
            self._verify_pdo_entries(s, ch)
        if cfg.distributed_clocks:
            self.dc_active = bool(m.config_dc())
            if self.dc_active:
                period_ns = round(cfg.cycle_period_s * 1e9)
                for k in self._by_position:
                    m.slaves[k].dc_sync(True, period_ns)
            else:
                _LOG.warning('distributed clocks requested but no slave offers them: '
                             'free-running cycle')
        self._check_state(SAFEOP_STATE, 'SAFE-OP')
        self._expected_wkc = m.expected_wkc
        self._resetting = True      # a drive found in FAULT gets fault resets while enabling
        try:
            # Inputs are valid in SAFE-OP: learn the actual positions before outputs are live.
            self._exchange_until(lambda: self._last_wkc == self._expected_wkc, 0.5,
                                 'first inputs')
            for ch in self._order:
                ch.hold()
            m.state = OP_STATE
            m.write_state()
            self._exchange_until(self._all_in_op, self.config.state_timeout_s, 'OP')
            self._operational = True
            for ch in self._order:
                ch.cia402.request_enable()
            self._exchange_until(self._all_enabled, cfg.enable_timeout_s, 'OPERATION ENABLED')
        finally:
            self._resetting = False
        for ch in self._order:
            ch.hold()

    def _assign_slaves(self, n: int) -> None:
        cfg = self.config
        m = self._m
        found = list(m.slaves)
        if n != len(cfg.slaves) or len(found) != len(cfg.slaves):
            raise BusFaultError(cfg.interface, f'found {n} slaves, the configuration has '
                                f'{len(cfg.slaves)}')
        aliases = {}
        for k, s in enumerate(found):
            try:
                aliases[int.from_bytes(s._fprd(0x0012, 2), 'little')] = k
            except Exception:  # noqa: BLE001 - alias unreadable: only position addressing
                pass
        self._by_position = {}
        for sc in cfg.slaves:
            if sc.position is not None:
                k = sc.position - 1
            elif sc.alias in aliases:
                k = aliases[sc.alias]
            else:
                raise BusFaultError(sc.name, f'no slave with alias {sc.alias:#06x} on the bus')
            s = found[k]
            got = (s.man, s.id)
            if got != (sc.vendor_id, sc.product_code) or (
                    sc.revision is not None and s.rev != sc.revision):
                raise BusFaultError(
                    sc.name, f'slave at bus position {k + 1} ({s.name!r}) has vendor '
                    f'{s.man:#010x} product {s.id:#010x} revision {s.rev:#010x}; configuration '
                    f'expects vendor {sc.vendor_id:#010x} product {sc.product_code:#010x}'
                    + (f' revision {sc.revision:#010x}' if sc.revision is not None else ''))
            if k in self._by_position:
                raise BusFaultError(sc.name, f'bus position {k + 1} already taken by '
                                    f'{self._by_position[k].config.name}')
            self._by_position[k] = self._channels[sc.name]

    def _verify_pdo_entries(self, slave, ch: DriveChannel) -> None:
        """Compare the slave's CoE PDO mapping (0x1C12/0x1C13) entry by entry with the config.

        Slaves without CoE mailbox are checked by size only (in _bring_up).
        """
        try:
            self._mailbox(slave.sdo_read, 0x1C12, 0)
        except Exception:  # noqa: BLE001 - no CoE mailbox: nothing more to compare
            return
        for assign, pdo_map, label in ((0x1C12, ch.config.rx, 'RxPDO'),
                                       (0x1C13, ch.config.tx, 'TxPDO')):
            try:
                found = self._read_pdo_layout(slave, assign)
            except Exception as exc:  # pysoem.SdoError, MailboxError, ...
                raise BusFaultError(ch.config.name, f'cannot read the {label} mapping '
                                    f'({assign:#06x}): {exc}') from exc
            want = {(8 * e.offset, e.index, e.subindex, 8 * e.size) for e in pdo_map.entries}
            if set(found) != want:
                extra = sorted(set(found) - want)
                missing = sorted(want - set(found))

                def fmt(items):
                    return ', '.join(f'{i:#06x}:{s} ({b} bit) at byte {o // 8}'
                                     for o, i, s, b in items) or 'none'

                raise BusFaultError(ch.config.name, f'PDO map mismatch in the {label}: the slave '
                                    f'maps {fmt(extra)} where the configuration expects '
                                    f'{fmt(missing)}')

    def _mailbox(self, fn, *args):
        """Call a pysoem mailbox function, retrying twice after a lost frame.

        A definitive answer (an SDO abort: pysoem.SdoError) is not retried.
        """
        retryable = tuple(getattr(self._soem, n) for n in ('WkcError', 'PacketError',
                                                           'MailboxError')
                          if hasattr(self._soem, n))
        for attempt in range(3):
            try:
                return fn(*args)
            except retryable:
                if attempt == 2:
                    raise
        raise AssertionError('unreachable')

    def _read_pdo_layout(self, slave, assign: int) -> list[tuple[int, int, int, int]]:
        """Return (bit offset, index, subindex, bit length) of every mapped non-padding object."""
        layout = []
        bit = 0
        rd = slave.sdo_read
        for i in range(1, self._mailbox(rd, assign, 0)[0] + 1):
            pdo = int.from_bytes(self._mailbox(rd, assign, i)[:2], 'little')
            for j in range(1, self._mailbox(rd, pdo, 0)[0] + 1):
                w = int.from_bytes(self._mailbox(rd, pdo, j)[:4], 'little')
                index, sub, bits = w >> 16, (w >> 8) & 0xFF, w & 0xFF
                if index:
                    layout.append((bit, index, sub, bits))
                bit += bits
        return layout

    def _check_state(self, state: int, label: str) -> None:
        m = self._m
        if m.state_check(state, round(self.config.state_timeout_s * 1e6)) == state:
            return
        m.read_state()
        bad = [(self._by_position[k].config.name, s.state, s.al_status)
               for k, s in enumerate(m.slaves) if s.state != state]
        if not bad:
            return
        name, st, code = bad[0]
        detail = ', '.join(f'{n}: {_state_name(s)} (AL status {c:#06x} '
                           f'{self._soem.al_status_code_to_string(c)})' for n, s, c in bad)
        raise BusFaultError(name, f'did not reach {label}: {detail}')

    def _all_in_op(self) -> bool:
        if self.cycle % 5:
            return False
        return self._m.read_state() == OP_STATE and all(
            s.state == OP_STATE for s in self._m.slaves)

    def _all_enabled(self) -> bool:
        for ch in self._order:
            if not ch.cia402.enabled:
                ch.hold()   # keep targets at the measured values until power is on
            if ch.cia402.faulted and not ch.cia402.fault_reset_pending:
                ch.cia402.request_fault_reset()
        return all(ch.cia402.enabled and ch.in_mode for ch in self._order)

    def _exchange_until(self, done, timeout_s: float, label: str) -> None:
        deadline = time.monotonic() + timeout_s
        while True:
            self._exchange()
            if self._fault is not None:
                raise BusFaultError(self._fault.device, f'while waiting for {label}: '
                                    f'{self._fault.reason}')
            if done():
                return
            if time.monotonic() > deadline:
                break
            self._pace()
        laggards = [ch for ch in self._order
                    if not (ch.cia402.enabled and ch.in_mode)] if self._operational else []
        if laggards:
            ch = laggards[0]
            raise BusFaultError(ch.config.name, f'{label} not reached within {timeout_s} s: '
                                f'power state {ch.cia402.state}, statusword '
                                f'{ch.statusword:#06x}, mode display {ch.mode_display} '
                                f'(requested {int(ch.mode)})')
        m = self._m
        m.read_state()
        bad = [(self._by_position[k].config.name, s.state) for k, s in enumerate(m.slaves)
               if s.state != OP_STATE]
        name = bad[0][0] if bad else self.config.interface
        raise BusFaultError(name, f'{label} not reached within {timeout_s} s' + (
            ': ' + ', '.join(f'{n} in {_state_name(s)}' for n, s in bad) if bad else
            f' (working counter {self._last_wkc}, expected {self._expected_wkc})'))

    def _pace(self) -> None:
        period = self.config.cycle_period_s
        now = time.monotonic()
        if self._next_tick is None or now - self._next_tick > 10 * period:
            self._next_tick = now
        self._next_tick += period
        delay = self._next_tick - time.monotonic()
        if delay > 0:
            time.sleep(delay)

    # ------------------------------------------------------------------ cyclic -------------
    def read(self) -> DriveStates:
        """Run one bus cycle and return the drives' states.

        Sends the process image staged by the last :meth:`write` (or the safe
        image in quick stop / fault), receives the inputs, checks the working
        counter, decodes the drives' actuals into SI units and advances the
        CiA 402 state machines. Never raises on bus problems: they appear as
        ``DriveStates.fault``.

        Returns:
            The states of this cycle.

        Raises:
            BusFaultError: If the master is not open.
        """
        if not self._is_open:
            raise BusFaultError(self.config.interface, 'EtherCAT master is not open')
        self._exchange()
        return self._make_states()

    def _exchange(self) -> None:
        m = self._m
        for k, ch in self._by_position.items():
            m.slaves[k].output = ch.pack()
        m.send_processdata()
        wkc = m.receive_processdata(self.config.receive_timeout_us, release_gil=True)
        self._last_stamp = time.monotonic()
        self._last_wkc = wkc
        self.cycle += 1
        expected = self._expected_wkc or m.expected_wkc
        if wkc != expected:
            self._wkc_errors += 1
            if self._wkc_errors >= self.config.wkc_error_cycles and self._fault is None:
                self._declare_wkc_fault(wkc, expected)
            self._apply_safety()
            return
        self._wkc_errors = 0
        for k, ch in self._by_position.items():
            try:
                ch.unpack(m.slaves[k].input)
            except Exception as exc:  # struct.error: wrong input size
                self._declare_fault(ch.config.name, f'TxPDO image unreadable: {exc}')
                continue
        for ch in self._order:
            was_enabled = ch.cia402.enabled
            try:
                ch.controlword = ch.cia402.step(ch.statusword)
            except ProtocolError as exc:
                ch.controlword = CMD_DISABLE_VOLTAGE
                self._declare_fault(ch.config.name, str(exc))
                continue
            if self._resetting:
                continue    # the reset procedure's own timeout names a drive that stays down
            if ch.cia402.faulted:
                self._declare_fault(ch.config.name, f'drive reports {ch.cia402.state.name}, '
                                    f'error code {ch.error_code:#06x}, statusword '
                                    f'{ch.statusword:#06x}')
            elif (was_enabled and not ch.cia402.enabled and ch.cia402.goal == 'enable'
                  and self._operational):
                self._declare_fault(ch.config.name, f'drive left OPERATION_ENABLED by itself: '
                                    f'now {ch.cia402.state.name}, statusword '
                                    f'{ch.statusword:#06x}')
        if self._mode_switch_deadline is not None:
            if all(ch.in_mode for ch in self._wheels):
                self._mode_switch_deadline = None
            elif time.monotonic() > self._mode_switch_deadline:
                ch = next(c for c in self._wheels if not c.in_mode)
                self._declare_fault(ch.config.name, f'drive did not switch to mode '
                                    f'{int(ch.mode)} within {self.config.mode_switch_timeout_s}'
                                    f' s (displays {ch.mode_display})')
        if self._operational and self.cycle % AL_CHECK_CYCLES == 0 and self._fault is None:
            self._check_al_states()
        self._apply_safety()

    def _check_al_states(self) -> None:
        m = self._m
        if m.read_state() == OP_STATE:
            return
        for k, s in enumerate(m.slaves):
            if s.state != OP_STATE:
                self._declare_fault(
                    self._by_position[k].config.name,
                    f'slave left OP: {_state_name(s.state)}, AL status code {s.al_status:#06x} '
                    f'({self._soem.al_status_code_to_string(s.al_status)})')
                return

    def _declare_wkc_fault(self, wkc: int, expected: int) -> None:
        lost = []
        try:
            self._m.read_state()
            lost = [(self._by_position[k].config.name, s.state)
                    for k, s in enumerate(self._m.slaves) if s.state != OP_STATE]
        except Exception:  # noqa: BLE001 - the diagnosis itself must not raise
            pass
        device = lost[0][0] if lost else self.config.interface
        detail = ('; not in OP: ' + ', '.join(f'{n} ({_state_name(s)})' for n, s in lost)
                  if lost else '; every slave still reports OP')
        what = 'no frame came back' if wkc < 0 else f'working counter {wkc}'
        self._declare_fault(device, f'{what}, expected {expected}, for '
                            f'{self._wkc_errors} consecutive cycles{detail}')

    def _declare_fault(self, device: str, reason: str) -> None:
        if self._fault is not None:
            return
        self._fault = BusFault(device, reason, self.cycle)
        _LOG.error('EtherCAT bus fault on %s: %s', device, reason)
        for ch in self._order:
            ch.hold()

    def _apply_safety(self) -> None:
        if self._fault is None and not self._quick_stop:
            return
        for ch in self._order:
            ch.target_velocity_counts = 0
            ch.target_torque_permille = 0
            if ch.cia402.faulted:
                ch.controlword = ch.controlword if ch.cia402.fault_reset_pending else \
                    CMD_DISABLE_VOLTAGE

    def _make_states(self) -> DriveStates:
        pos = np.fromiter((c.position_rad for c in self._order), float, 8)
        vel = np.fromiter((c.velocity_rad_s for c in self._order), float, 8)
        eff = np.fromiter((c.torque_nm for c in self._order), float, 8)
        for a in (pos, vel, eff):
            a.flags.writeable = False
        drives = tuple(DriveStatus(c.config.name, c.cia402.state, c.statusword, c.mode_display,
                                   c.error_code) for c in self._order)
        st = DriveStates(
            names=JOINT_ORDER, position=pos, velocity=vel, effort=eff, drives=drives,
            wheel_mode=self._wheel_mode,
            mode_switch_pending=self._mode_switch_deadline is not None,
            enabled=all(c.cia402.enabled for c in self._order), quick_stop=self._quick_stop,
            fault=self._fault, wkc=self._last_wkc,
            wkc_ok=self._last_wkc == self._expected_wkc, cycle=self.cycle,
            stamp_s=self._last_stamp)
        self._last_states = st
        return st

    def write(self, steer_positions, wheel_mode, wheel_values) -> CommandReport:
        """Check, limit and stage the command for the next cycle.

        Args:
            steer_positions: Steering angles in rad, shape (4,), STEER_JOINTS order.
            wheel_mode: :class:`WheelMode` (or 'torque' / 'velocity'). A change
                is only accepted while every wheel turns slower than
                ``standstill_velocity_rad_s``; the wheel targets are zero until
                all four wheel drives display the new mode.
            wheel_values: Wheel torques in Nm (torque mode) or rates in rad/s
                (velocity mode), shape (4,), DRIVE_JOINTS order.

        Returns:
            What was staged (clamped joints, pending mode switch); nothing is
            staged while a quick stop is latched (``applied`` False).

        Raises:
            BusFaultError: If the bus is in its fault state (names the device)
                or not open.
            ShapeError, NonFiniteError: If an array has the wrong shape or
                non-finite entries (nothing is staged).
            ConfigError: If ``wheel_mode`` names no wheel mode.
            InfeasibleError: If a wheel-mode switch is requested while a wheel turns.
        """
        if self._fault is not None:
            raise BusFaultError(self._fault.device, f'commands refused until reset_fault(): '
                                f'{self._fault.reason}')
        if not self._operational:
            raise BusFaultError(self.config.interface, 'EtherCAT master is not operational')
        steer = check_vector('steer_positions', steer_positions, 4)
        wheels = check_vector('wheel_values', wheel_values, 4)
        mode = WheelMode.parse(wheel_mode)
        if self._quick_stop:
            return CommandReport(False, (), self._mode_switch_deadline is not None)
        if mode is not self._wheel_mode:
            w = max(abs(c.velocity_rad_s) for c in self._wheels)
            if w >= self.config.standstill_velocity_rad_s:
                raise InfeasibleError(
                    f'wheel mode switch {self._wheel_mode.value} -> {mode.value} refused: '
                    f'wheels turn at up to {w:.3f} rad/s (must be below '
                    f'{self.config.standstill_velocity_rad_s} rad/s)')
            self._wheel_mode = mode
            for c in self._wheels:
                c.request_mode(mode.mode_of_operation)
            self._mode_switch_deadline = time.monotonic() + self.config.mode_switch_timeout_s
        clamped = []
        for c, v in zip(self._steer, steer, strict=True):
            if c.set_position(float(v)):
                clamped.append(c.config.name)
        pending = self._mode_switch_deadline is not None
        for c, v in zip(self._wheels, wheels, strict=True):
            if pending:
                c.hold()
                continue
            lim = c.set_torque(float(v)) if mode is WheelMode.TORQUE else \
                c.set_velocity(float(v))
            if lim:
                clamped.append(c.config.name)
        return CommandReport(True, tuple(clamped), pending)

    # ------------------------------------------------------------------ safety -------------
    def quick_stop(self) -> None:
        """Latch a quick stop: steering holds its measured position, wheels get zero torque/rate.

        The drives stay in OPERATION_ENABLED (so the steering keeps holding);
        :meth:`write` stages nothing until :meth:`resume`.
        """
        if not self._quick_stop:
            self._quick_stop = True
            for ch in self._order:
                ch.hold()

    def resume(self) -> None:
        """Leave a latched quick stop; steering targets restart from the measured positions.

        Raises:
            BusFaultError: If the bus is in its fault state (use reset_fault first).
        """
        if self._fault is not None:
            raise BusFaultError(self._fault.device, 'cannot resume while faulted: '
                                f'{self._fault.reason}')
        if self._quick_stop:
            for ch in self._order:
                ch.hold()
            self._quick_stop = False

    def reset_fault(self, timeout_s: float | None = None) -> None:
        """Leave the fault state: recover lost slaves, reset drive faults, re-enable all drives.

        Slaves not in OP are brought back (recovered if they lost their
        address, AL error acknowledged, SAFE-OP → OP); faulted drives get a
        controlword bit 7 rising edge; then every drive is taken to
        OPERATION_ENABLED with steering targets at the measured positions and
        zero wheel targets. Cycles the bus itself while doing so.

        Args:
            timeout_s: Time allowed in s (default: state_timeout_s + enable_timeout_s).

        Raises:
            BusFaultError: Naming the device that could not be recovered; the
                bus stays in its fault state.
        """
        if not self._is_open:
            raise BusFaultError(self.config.interface, 'EtherCAT master is not open')
        if self._fault is None:
            return
        timeout_s = timeout_s if timeout_s is not None else (
            self.config.state_timeout_s + self.config.enable_timeout_s)
        deadline = time.monotonic() + timeout_s
        m = self._m
        m.read_state()
        for k, s in enumerate(m.slaves):
            if s.state == OP_STATE:
                continue
            name = self._by_position[k].config.name
            if s.state == 0:
                if s.recover(round(self.config.state_timeout_s * 1e6)) <= 0:
                    raise BusFaultError(name, 'slave still not answering')
                s.reconfig(round(self.config.state_timeout_s * 1e6))
            s.state = (s.state & 0x0F) | STATE_ACK if s.state & 0x10 else s.state
            s.write_state()
            s.state = OP_STATE
            s.write_state()
        self._wkc_errors = 0
        old = self._fault
        self._fault = None
        self._resetting = True
        try:
            for ch in self._order:
                ch.hold()
                ch.cia402.request_fault_reset()
                ch.cia402.request_enable()
            self._exchange_until(self._all_in_op, max(0.05, deadline - time.monotonic()), 'OP')
            self._exchange_until(self._all_enabled, max(0.05, deadline - time.monotonic()),
                                 'OPERATION ENABLED')
        except BusFaultError as exc:
            if self._fault is None:
                self._fault = BusFault(exc.device, f'reset failed: {exc}', self.cycle)
            for ch in self._order:
                ch.hold()
            self._apply_safety()
            raise
        finally:
            self._resetting = False
        for ch in self._order:
            ch.hold()
        _LOG.info('EtherCAT fault on %s reset (%s)', old.device, old.reason)

    # ------------------------------------------------------------------ shutdown -----------
    def close(self) -> None:
        """Disable the drives (power stage off), take the bus to INIT and close the interface."""
        if not self._is_open:
            return
        try:
            if self._operational:
                for ch in self._order:
                    ch.hold()
                    ch.cia402.request_disable()
                for _ in range(20):
                    self._exchange()
                    if all(ch.cia402.state in (PowerState.SWITCH_ON_DISABLED,
                                               PowerState.FAULT, None) for ch in self._order):
                        break
                    self._pace()
        except Exception:  # noqa: BLE001 - closing must not raise; the watchdog stops drives
            _LOG.exception('error while disabling drives at close')
        self._close_quietly()

    def _close_quietly(self) -> None:
        m, self._m = self._m, None
        self._is_open = False
        self._operational = False
        if m is None:
            return
        try:
            m.state = INIT_STATE
            m.write_state()
        except Exception:  # noqa: BLE001
            pass
        try:
            m.close()
        except Exception:  # noqa: BLE001
            pass

    def __enter__(self) -> EtherCatMaster:
        """Open the bus."""
        self.open()
        return self

    def __exit__(self, *exc) -> None:
        """Close the bus."""
        self.close()
