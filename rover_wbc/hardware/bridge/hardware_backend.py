"""The rover's hardware as a :class:`~rover_wbc.bridge.robot_backend.RobotBackend`.

:class:`HardwareBackend` composes the two buses behind the interface the
simulator's backend also implements:

* the wheel modules on EtherCAT (:class:`~rover_wbc.hardware.ethercat.EtherCatMaster`:
  four steering drives in CSP, four wheel drives in CST or CSV), cycled by
  this backend's own thread ``ethercat-cycle`` at the bus period (1 kHz),
  which also integrates the wheel odometry
  (:class:`~rover_wbc.wheel_odometry.WheelOdometry`) from every good cycle
  (:meth:`read` builds the estimate);
* the arm on CAN (an :class:`~rover_wbc.hardware.can_arm.ArmBackend`, the
  :class:`~rover_wbc.hardware.can_arm.CanArmBus`), which cycles itself at
  the arm rate (sample and hold: commands written faster are down-sampled);
  this backend's thread ``arm-supervisor`` watches it and, in the safe
  stop, writes the arm's hold torques (:class:`~rover_wbc.hardware.bridge.arm_hold.ArmHold`)
  at the arm rate.

Commands. :meth:`HardwareBackend.write` stores the whole-body command; the
EtherCAT thread stages it every cycle (the master limits position, step,
rate and torque of every value before packing it; CSP targets are
rate-limited per cycle, so the same command is re-staged until replaced);
the arm torques go to the arm bus at once (clipped to its limits before
encoding). The steering rate feed-forward is not used (CSP drives take
positions only). A wheel-mode switch (torque ↔ velocity) is only made
while every wheel is below the bus's standstill rate; until then the
wheels get zero in their current mode and :attr:`BusReport.warning` says so.

Safe stop (:meth:`HardwareBackend.safe_stop`, held until the next
:meth:`write`): steering holds its measured position and the wheels get zero
torque (CST) or zero rate (CSV) through the master's latched quick stop; the
arm holds its pose (gravity-compensated PD hold).

Faults. Any bus fault (EtherCAT: working counter, a slave lost or out of OP,
a drive in FAULT or leaving OPERATION ENABLED; CAN: heartbeat or feedback
lost, a drive fault, error passive, bus off, a failed send) puts the faulted
bus in its own safe state (done by its master at once) and the other bus in
the safe stop; the faulted bus gets no commands, and :meth:`write` does not
leave the safe stop, until :meth:`reset` has brought every faulted bus back.
:meth:`faults` and :meth:`reports` name the device.

Thread use: :meth:`read`, :meth:`write`, :meth:`safe_stop`, :meth:`reports`
from one controlling thread (the bridge node's executor) while the two
threads run; the EtherCAT master is only ever touched by its thread (the
reset of a faulted EtherCAT bus too), the arm bus's reset by the arm thread.
"""

from __future__ import annotations

import logging
import threading
import time

import numpy as np

from rover_wbc.bridge.backend_state import BackendState, JointStateSample, OdometrySample
from rover_wbc.bridge.robot_backend import RobotBackend
from rover_wbc.exceptions import BusFaultError, ConfigError, InfeasibleError
from rover_wbc.hardware.bridge.arm_hold import ArmHold
from rover_wbc.hardware.bridge.bus_report import (
    CAN_BUS,
    ETHERCAT_BUS,
    BusFaultReport,
    BusReport,
    BusState,
)
from rover_wbc.hardware.can_arm.arm_backend import ArmBackend
from rover_wbc.hardware.can_arm.arm_states import ArmStates
from rover_wbc.hardware.ethercat import DriveStates, EtherCatMaster, WheelMode
from rover_wbc.robot_state import PlatformMode, WholeBodyCommand
from rover_wbc.steering_kinematics import SteeringKinematics
from rover_wbc.wheel_odometry import WheelOdometry

_LOG = logging.getLogger(__name__)

_WHEEL_MODE = {PlatformMode.TORQUE: WheelMode.TORQUE, PlatformMode.VELOCITY: WheelMode.VELOCITY}
_OVERRUN_PERIODS = 10
"""A cycle later than this many periods re-bases the schedule (counted as an overrun)."""


class _Reset:
    """A reset request handed to a bus thread, and its outcome."""

    def __init__(self) -> None:
        self.done = threading.Event()
        self.ok = False
        self.message = ''


class HardwareBackend(RobotBackend):
    """Robot backend on the rover's EtherCAT and CAN buses (see the module docstring).

    Args:
        ethercat: The wheel-module master (not yet opened).
        arm: The arm backend (not yet started).
        kinematics: Steering kinematics of the rover (for the wheel odometry).
        arm_hold: The arm's safe-stop hold.
        arm_period_s: Period of the arm supervisor (the arm bus's cycle period), s.
        odometry: Wheel odometry to integrate (default: ``WheelOdometry(kinematics)``).
        start_timeout_s: Time :meth:`start` waits for the first samples, s.

    Raises:
        ConfigError: On arguments of the wrong type or a non-positive period.
    """

    def __init__(
        self,
        ethercat: EtherCatMaster,
        arm: ArmBackend,
        kinematics: SteeringKinematics,
        arm_hold: ArmHold,
        arm_period_s: float,
        odometry: WheelOdometry | None = None,
        start_timeout_s: float = 1.0,
    ) -> None:
        """Keep the parts; nothing touches a bus before :meth:`start`."""
        for name, value, kind in (
            ('ethercat', ethercat, EtherCatMaster),
            ('arm', arm, ArmBackend),
            ('kinematics', kinematics, SteeringKinematics),
            ('arm_hold', arm_hold, ArmHold),
        ):
            if not isinstance(value, kind):
                raise ConfigError(f'{name}: expected a {kind.__name__}, '
                                  f'got {type(value).__name__}')
        if not arm_period_s > 0.0:
            raise ConfigError(f'arm_period_s: must be > 0 s, got {arm_period_s!r}')
        self._ecat = ethercat
        self._arm = arm
        self._hold = arm_hold
        self._arm_period = float(arm_period_s)
        self._odometry = odometry if odometry is not None else WheelOdometry(kinematics)
        if not isinstance(self._odometry, WheelOdometry):
            raise ConfigError(f'odometry: expected a WheelOdometry, got {type(odometry)}')
        self._start_timeout = float(start_timeout_s)
        self._period = float(ethercat.config.cycle_period_s)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._started = False
        # Shared state (under _lock).
        self._command: WholeBodyCommand | None = None
        self._safe_requested = True     # the safe stop until the first write
        self._faults: dict[str, BusFaultReport] = {}
        self._reset_requests: dict[str, _Reset] = {}
        self._resetting: set[str] = set()
        self._sample: tuple | None = None   # (stamp_s, position(8), velocity(8), effort(8))
        self._odom_lock = threading.Lock()  # the odometry is advanced by the EtherCAT thread
        self._ecat_info: dict = {}
        self._mode_warning = ''
        # Counters (written by one thread each).
        self.ethercat_cycles = 0
        """EtherCAT cycles run by the backend's thread."""
        self.ethercat_overruns = 0
        """EtherCAT cycles that started more than 10 periods late (schedule re-based)."""
        self.arm_hold_writes = 0
        """Hold-torque commands written to the arm bus by the supervisor."""
        self.arm_command_writes = 0
        """Commanded arm torques written to the arm bus."""
        self.mode_switch_refusals = 0
        """Cycles in which a wheel-mode switch waited for the wheels to stop."""
        self._max_cycle_period = 0.0

    # ------------------------------------------------------------------ properties
    @property
    def period(self) -> float:
        """EtherCAT cycle period, s."""
        return self._period

    @property
    def arm_period(self) -> float:
        """Arm supervisor period, s."""
        return self._arm_period

    @property
    def time(self) -> float:
        """``time.monotonic()`` of the latest EtherCAT sample, s (0 before the first)."""
        sample = self._sample
        return sample[0] if sample is not None else 0.0

    @property
    def ethercat(self) -> EtherCatMaster:
        """The wheel-module master (touch it only from the backend's thread)."""
        return self._ecat

    @property
    def arm(self) -> ArmBackend:
        """The arm backend."""
        return self._arm

    @property
    def safe_stopped(self) -> bool:
        """True while the safe stop is applied (requested, or any bus faulted)."""
        with self._lock:
            return self._safe_requested or bool(self._faults)

    @property
    def started(self) -> bool:
        """True between a successful :meth:`start` and :meth:`close`."""
        return self._started

    def faults(self) -> tuple[BusFaultReport, ...]:
        """Return the outstanding bus faults (cleared by a successful :meth:`reset`)."""
        with self._lock:
            return tuple(self._faults[b] for b in (ETHERCAT_BUS, CAN_BUS) if b in self._faults)

    # ------------------------------------------------------------------ life cycle
    def start(self) -> None:
        """Bring both buses up and start the threads; the safe stop holds until a write.

        The arm comes up first (CANopen NMT, SDO configuration, CiA 402
        enable), then the EtherCAT bus (INIT → OP, drives enabled).

        Raises:
            BusFaultError: Naming the device that failed its bring-up
                (everything started is stopped again).
            ConfigError: As the buses' bring-up (e.g. a drive's rated torque).
        """
        if self._started:
            return
        self._arm.start()
        try:
            self._ecat.open()
        except BaseException:
            self._arm.stop()
            raise
        self._stop.clear()
        self._threads = [
            threading.Thread(target=self._run_ethercat, name='ethercat-cycle', daemon=True),
            threading.Thread(target=self._run_arm, name='arm-supervisor', daemon=True),
        ]
        for t in self._threads:
            t.start()
        self._started = True
        deadline = time.monotonic() + self._start_timeout
        while self._sample is None:
            if time.monotonic() > deadline:
                self.close()
                raise BusFaultError(self._ecat.config.interface,
                                    f'no EtherCAT sample within {self._start_timeout} s of start')
            time.sleep(self._period)

    def close(self) -> None:
        """Stop the threads, disable the wheel drives, put the arm in its safe mode, close."""
        self._stop.set()
        for t in self._threads:
            t.join(timeout=5.0)
        self._threads = []
        if self._started:
            try:
                self._ecat.close()
            finally:
                self._arm.stop()
        self._started = False

    # ------------------------------------------------------------------ RobotBackend
    def read(self) -> BackendState:
        """Return the newest sample: 8 wheel-module joints (EtherCAT), 6 arm joints (CAN), odom.

        The stamp is that of the EtherCAT sample (``time.monotonic()``, s);
        the arm values are the newest CAN feedback.

        Raises:
            BusFaultError: Before the first EtherCAT sample (not started).
        """
        sample = self._sample
        if sample is None:
            raise BusFaultError(self._ecat.config.interface, 'no EtherCAT sample yet: start()')
        stamp, pos8, vel8, eff8 = sample
        arm = self._arm.read()
        joints = JointStateSample(
            stamp=stamp,
            position=np.concatenate((pos8, arm.position_rad)),
            velocity=np.concatenate((vel8, arm.velocity_rad_s)),
            effort=np.concatenate((eff8, arm.effort_nm)),
        )
        with self._odom_lock:
            est = self._odometry.estimate
        odom = OdometrySample.planar(
            stamp, est.pose_odom, est.twist_body,
            pose_covariance=est.pose_covariance, twist_covariance=est.twist_covariance)
        return BackendState(joints=joints, odom=odom)

    def write(self, command: WholeBodyCommand) -> None:
        """Apply ``command`` until replaced; leaves the safe stop unless a bus is faulted.

        Raises:
            ConfigError: If ``command`` is not a WholeBodyCommand.
        """
        if not isinstance(command, WholeBodyCommand):
            raise ConfigError(f'command: expected a WholeBodyCommand, '
                              f'got {type(command).__name__}')
        with self._lock:
            self._command = command
            if self._faults:
                return
            self._safe_requested = False
            self._write_arm(command.arm_torques, hold=False)

    def safe_stop(self) -> None:
        """Apply the safe stop (steering holds, wheels zero, arm holds its pose) until a write."""
        with self._lock:
            self._safe_requested = True

    def cycle(self) -> None:
        """Nothing to do: both buses are cycled by their own threads (see the module docstring)."""

    # ------------------------------------------------------------------ reset
    def reset(self, timeout_s: float = 10.0) -> tuple[bool, str]:
        """Reset every faulted bus; the safe stop holds until the next :meth:`write`.

        The EtherCAT master recovers lost slaves, resets drive faults and
        re-enables the drives; the arm bus is brought up again (NMT, SDO,
        CiA 402 enable with fault reset). A bus without a fault is left as it is.

        Args:
            timeout_s: Time to wait for the bus threads, s.

        Returns:
            (success, message): success is True if no fault is outstanding
            afterwards; the message names what was reset or what failed.
        """
        with self._lock:
            faulted = [b for b in (ETHERCAT_BUS, CAN_BUS) if b in self._faults]
            if not faulted:
                return True, 'no bus fault to reset'
            dead = [b for b in faulted if not self._thread_alive(b)]
            if dead:
                return False, (f'the {", ".join(dead)} thread is not running (stopped or '
                               f'failed): close the backend and start it again')
            self._safe_requested = True
            requests = {}
            for bus in faulted:
                requests[bus] = self._reset_requests.setdefault(bus, _Reset())
        deadline = time.monotonic() + timeout_s
        messages, ok = [], True
        for bus, req in requests.items():
            if not req.done.wait(max(0.0, deadline - time.monotonic())):
                ok = False
                messages.append(f'{bus}: reset still running after {timeout_s} s')
                continue
            ok = ok and req.ok
            messages.append(f'{bus}: {req.message}')
        return ok, '; '.join(messages)

    def _thread_alive(self, bus: str) -> bool:
        name = 'ethercat-cycle' if bus == ETHERCAT_BUS else 'arm-supervisor'
        return any(t.name == name and t.is_alive() for t in self._threads)

    # ------------------------------------------------------------------ reports
    def health_key(self) -> tuple:
        """Return a cheap value that changes whenever :meth:`reports` would change its levels.

        (Faults, resets in progress, the safe stop and the warnings; for
        sending diagnostics at once on a change.)
        """
        with self._lock:
            return (tuple(self._faults.values()), tuple(sorted(self._resetting)),
                    self._safe_requested, self._mode_warning)

    def reports(self) -> tuple[BusReport, BusReport]:
        """Return the health of the EtherCAT and the CAN bus (for diagnostics)."""
        with self._lock:
            faults = dict(self._faults)
            resetting = set(self._resetting)
            safe = self._safe_requested or bool(faults)
            info = dict(self._ecat_info)
            mode_warning = self._mode_warning

        def state(bus: str) -> BusState:
            if not self._started:
                return BusState.STOPPED
            if bus in resetting:
                return BusState.RESETTING
            if bus in faults:
                return BusState.FAULT
            return BusState.SAFE_STOP if safe else BusState.RUNNING

        cfg = self._ecat.config
        ecat_values = (
            ('interface', cfg.interface),
            ('cycle_period_s', f'{cfg.cycle_period_s:g}'),
            ('cycles', str(self.ethercat_cycles)),
            ('overruns', str(self.ethercat_overruns)),
            ('max_cycle_period_s', f'{self._max_cycle_period:.6f}'),
            ('working_counter', str(info.get('wkc', ''))),
            ('expected_working_counter', str(self._ecat.expected_wkc)),
            ('wheel_mode', str(info.get('wheel_mode', ''))),
            ('drives_enabled', str(info.get('enabled', ''))),
            ('distributed_clocks', str(self._ecat.dc_active)),
        )
        arm = self._arm.read() if self._started else None
        channels = self._arm_channels()
        arm_values = [('channels', channels), ('period_s', f'{self._arm_period:g}'),
                      ('hold_writes', str(self.arm_hold_writes)),
                      ('command_writes', str(self.arm_command_writes))]
        if arm is not None:
            arm_values += [(f'{name} state', s) for name, s in zip(arm.names, arm.drive_states,
                                                                   strict=True)]
        return (
            BusReport(ETHERCAT_BUS, cfg.interface, state(ETHERCAT_BUS), faults.get(ETHERCAT_BUS),
                      mode_warning, ecat_values),
            BusReport(CAN_BUS, channels, state(CAN_BUS), faults.get(CAN_BUS), '',
                      tuple(arm_values)),
        )

    def _arm_channels(self) -> str:
        config = getattr(self._arm, 'config', None)
        buses = getattr(config, 'buses', ())
        return ','.join(b.channel for b in buses) or type(self._arm).__name__

    # ------------------------------------------------------------------ EtherCAT thread
    def _run_ethercat(self) -> None:
        try:
            self._ethercat_loop()
        except Exception as exc:  # any failure here must still end in a reported safe state
            _LOG.exception('EtherCAT cycle thread failed')
            self._record(ETHERCAT_BUS, self._ecat.config.interface,
                         f'EtherCAT cycle thread failed: {exc!r}; bus no longer cycled')

    def _ethercat_loop(self) -> None:
        period = self._period
        next_tick = time.monotonic()
        last = None
        while not self._stop.is_set():
            request = self._reset_requests.get(ETHERCAT_BUS)
            if request is not None:
                self._reset_ethercat(request)
                next_tick = time.monotonic()
            states = self._ecat.read()
            self._after_exchange(states)
            now = time.monotonic()
            if last is not None:
                self._max_cycle_period = max(self._max_cycle_period, now - last)
            last = now
            next_tick += period
            if now - next_tick > _OVERRUN_PERIODS * period:
                self.ethercat_overruns += 1
                next_tick = now
            delay = next_tick - time.monotonic()
            if delay > 0.0:
                self._stop.wait(delay)

    def _after_exchange(self, states: DriveStates) -> None:
        """Record the sample and any fault, then stage the next command (or the safe stop)."""
        self.ethercat_cycles += 1
        if states.wkc_ok:
            with self._odom_lock:
                try:
                    self._odometry.advance(
                        states.stamp_s, states.steer_positions, states.wheel_velocities)
                except ConfigError as exc:   # a stamp going backwards: restart the time base
                    _LOG.warning('wheel odometry: %s', exc)
                    est = self._odometry.estimate
                    self._odometry.reset(est.pose_odom, est.pose_covariance)
            self._sample = (states.stamp_s, states.position, states.velocity, states.effort)
        self._ecat_info = {'wkc': states.wkc, 'wheel_mode': states.wheel_mode.value,
                           'enabled': states.enabled}
        if states.fault is not None:
            self._record(ETHERCAT_BUS, states.fault.device, states.fault.reason)
            return      # the master sends its safe image and refuses commands
        with self._lock:
            safe = self._safe_requested or bool(self._faults)
            command = self._command
        m = self._ecat
        if safe or command is None:
            if not m.quick_stop_active:
                m.quick_stop()
            return
        if m.quick_stop_active:
            m.resume()
        values = command.wheel_torques if command.platform_mode is PlatformMode.TORQUE else \
            command.wheel_rates
        mode = _WHEEL_MODE[command.platform_mode]
        try:
            try:
                report = m.write(command.steering_angles, mode, values)
                warning = 'wheel mode switch in progress' if report.mode_switch_pending else ''
            except InfeasibleError:
                self.mode_switch_refusals += 1
                m.write(command.steering_angles, m.wheel_mode, np.zeros(4))
                warning = (f'wheel mode switch {m.wheel_mode.value} -> {mode.value} waits for '
                           f'standstill (|rate| < {m.config.standstill_velocity_rad_s:g} rad/s); '
                           f'wheels at zero {m.wheel_mode.value} meanwhile')
        except BusFaultError as exc:  # a fault declared in this very cycle
            self._record(ETHERCAT_BUS, exc.device, str(exc))
            return
        self._mode_warning = warning

    def _reset_ethercat(self, request: _Reset) -> None:
        with self._lock:
            self._resetting.add(ETHERCAT_BUS)
        try:
            self._ecat.reset_fault()
        except BusFaultError as exc:
            request.ok, request.message = False, f'reset failed on {exc.device}: {exc}'
        else:
            request.ok, request.message = True, 'reset: every drive OPERATION ENABLED again'
            with self._lock:
                self._faults.pop(ETHERCAT_BUS, None)
            _LOG.info('EtherCAT bus reset')
        finally:
            with self._lock:
                self._resetting.discard(ETHERCAT_BUS)
                self._reset_requests.pop(ETHERCAT_BUS, None)
            request.done.set()

    # ------------------------------------------------------------------ arm thread
    def _run_arm(self) -> None:
        try:
            self._arm_loop()
        except Exception as exc:  # noqa: BLE001 - report it; the arm bus keeps its own safety
            _LOG.exception('arm supervisor thread failed')
            self._record(CAN_BUS, self._arm_channels(),
                         f'arm supervisor thread failed: {exc!r}; no hold torques any more')

    def _arm_loop(self) -> None:
        period = self._arm_period
        next_tick = time.monotonic()
        holding = False
        while not self._stop.is_set():
            request = self._reset_requests.get(CAN_BUS)
            if request is not None:
                self._reset_arm(request)
                holding = False
                next_tick = time.monotonic()
            states = self._arm.read()
            if states.faults:
                first = states.faults[0]
                self._record(CAN_BUS, first.device, f'{first.kind}: {first.detail}')
                holding = False
            else:
                with self._lock:
                    safe = self._safe_requested or bool(self._faults)
                    if safe:
                        if not holding:
                            self._hold.latch(states.position_rad)
                            holding = True
                        self._write_arm(self._hold_torques(states), hold=True)
                    else:
                        holding = False
            next_tick += period
            now = time.monotonic()
            if now - next_tick > _OVERRUN_PERIODS * period:
                next_tick = now
            self._stop.wait(max(0.0, next_tick - now))

    def _hold_torques(self, states: ArmStates) -> np.ndarray:
        return self._hold.torques(states.position_rad, states.velocity_rad_s)

    def _write_arm(self, torques: np.ndarray, hold: bool) -> None:
        """Write arm torques (caller holds _lock); a fault is recorded by the supervisor."""
        if CAN_BUS in self._faults:
            return
        try:
            self._arm.write(torques)
        except BusFaultError:
            return      # the arm bus just faulted; the supervisor records it next period
        if hold:
            self.arm_hold_writes += 1
        else:
            self.arm_command_writes += 1

    def _reset_arm(self, request: _Reset) -> None:
        with self._lock:
            self._resetting.add(CAN_BUS)
        try:
            self._arm.reset()
        except (BusFaultError, ConfigError) as exc:
            device = getattr(exc, 'device', self._arm_channels())
            request.ok, request.message = False, f'reset failed on {device}: {exc}'
        else:
            request.ok, request.message = True, 'reset: every arm drive OPERATION ENABLED again'
            with self._lock:
                self._faults.pop(CAN_BUS, None)
            _LOG.info('arm bus reset')
        finally:
            with self._lock:
                self._resetting.discard(CAN_BUS)
                self._reset_requests.pop(CAN_BUS, None)
            request.done.set()

    # ------------------------------------------------------------------ faults
    def _record(self, bus: str, device: str, reason: str) -> None:
        """Latch the first fault of ``bus`` (the safe stop follows from it)."""
        with self._lock:
            if bus in self._faults:
                return
            report = BusFaultReport(bus, device, reason, time.monotonic())
            self._faults[bus] = report
            self._safe_requested = True
        _LOG.error('%s', report.message())
