"""Device side of an emulated CiA 402 servo drive (the application behind an emulated ESC).

Written independently of rover_wbc.hardware.cia402 (which is the master
side), so that tests of the master against this model check the master
against a second reading of CiA 402 rather than against itself.

Units are the drive's own: position in counts, velocity in counts/s, torque
in per mille of rated torque. The mechanics are a rigid joint of inertia
``inertia_kgm2`` with viscous damping, seen through ``counts_per_rad``.
"""

from __future__ import annotations

import math

# Device states, encoded as the statusword bits 0-6 they show (bit 4 voltage enabled).
NOT_READY = 0x0000
SWITCH_ON_DISABLED = 0x0040
READY_TO_SWITCH_ON = 0x0031
SWITCHED_ON = 0x0033
OPERATION_ENABLED = 0x0037
QUICK_STOP_ACTIVE = 0x0017
FAULT_REACTION_ACTIVE = 0x001F
FAULT = 0x0008

MODE_CSP = 8
MODE_CSV = 9
MODE_CST = 10
SUPPORTED_MODES = (MODE_CSP, MODE_CSV, MODE_CST)

ERR_INJECTED = 0x5530          # default injected fault code (e.g. 'hardware: data storage')
ERR_SYNC = 0x8700              # left OP while enabled / SM watchdog ('sync controller')

_I32 = 2**31


def _wrap_i32(v: float) -> int:
    i = int(round(v))
    return (i + _I32) % (2 * _I32) - _I32


class DriveModel:
    """One emulated CiA 402 drive.

    Call :meth:`step` once per process-data cycle with the decoded RxPDO
    values; read the TxPDO values from :meth:`tx_values`.
    """

    def __init__(self, name: str, period_s: float, counts_per_rad: float,
                 rated_torque_nm: float, initial_position_counts: int = 0) -> None:
        """Create a drive at rest in NOT_READY_TO_SWITCH_ON."""
        self.name = name
        self.dt = period_s
        self.counts_per_rad = counts_per_rad
        self.rated_torque_nm = rated_torque_nm
        self.inertia_kgm2 = 0.05
        self.damping_nms = 0.02
        self.tau_position_s = 0.005
        self.tau_velocity_s = 0.010
        self.tau_torque_s = 0.002
        self.stiffness_permille_per_rad = 2000.0
        self.quick_stop_decel_rad_s2 = 50.0
        self.max_torque_permille = 1000   # 0x6072
        self.supported_modes = SUPPORTED_MODES
        self.fault_reaction_cycles = 3
        self.mode_switch_cycles = 2
        self.state = NOT_READY
        self.prev_controlword = 0
        self.mode_request = 0
        self.mode_display = 0
        self._mode_countdown = 0
        self.position = float(initial_position_counts)   # counts, unwrapped
        self.velocity = 0.0                               # counts/s
        self.torque = 0.0                                 # per mille
        self.error_code = 0
        self.fault_persistent = False
        self._fault_countdown = 0
        self.cycles = 0
        self.reset_log()

    # -- logging for the tests -------------------------------------------------------------
    def reset_log(self) -> None:
        """Forget the recorded extremes of received targets."""
        self.log = {
            'cycles_enabled': 0,
            'target_position_min': None, 'target_position_max': None,
            'target_velocity_absmax': 0, 'target_torque_absmax': 0,
            'max_position_step': 0,
            'enabled_targets_after_mark': 0,
        }
        self._last_target_position = None
        self._mark = False

    def mark(self) -> None:
        """Start counting cycles in which a non-zero wheel or moving steering target arrives."""
        self._mark = True
        self.log['enabled_targets_after_mark'] = 0

    def _record(self, rx: dict) -> None:
        lg = self.log
        lg['cycles_enabled'] += 1
        mode = self.mode_display
        if mode == MODE_CSP:
            tp = rx['target_position']
            lg['target_position_min'] = tp if lg['target_position_min'] is None else min(
                lg['target_position_min'], tp)
            lg['target_position_max'] = tp if lg['target_position_max'] is None else max(
                lg['target_position_max'], tp)
            if self._last_target_position is not None:
                step = abs(tp - self._last_target_position)
                lg['max_position_step'] = max(lg['max_position_step'], step)
                if self._mark and step != 0:
                    lg['enabled_targets_after_mark'] += 1
            self._last_target_position = tp
        elif mode == MODE_CSV:
            lg['target_velocity_absmax'] = max(lg['target_velocity_absmax'],
                                               abs(rx['target_velocity']))
            if self._mark and rx['target_velocity'] != 0:
                lg['enabled_targets_after_mark'] += 1
        elif mode == MODE_CST:
            lg['target_torque_absmax'] = max(lg['target_torque_absmax'], abs(rx['target_torque']))
            if self._mark and rx['target_torque'] != 0:
                lg['enabled_targets_after_mark'] += 1

    # -- fault injection -------------------------------------------------------------------
    def inject_fault(self, code: int = ERR_INJECTED, persistent: bool = False) -> None:
        """Enter FAULT_REACTION_ACTIVE with ``code`` in 0x603F (then FAULT after a few cycles)."""
        self.error_code = code
        self.fault_persistent = persistent
        if self.state not in (FAULT, FAULT_REACTION_ACTIVE):
            self.state = FAULT_REACTION_ACTIVE
            self._fault_countdown = self.fault_reaction_cycles

    def clear_fault_cause(self) -> None:
        """Let the next fault reset succeed."""
        self.fault_persistent = False

    def communication_lost(self) -> None:
        """React to the ESC leaving OP (SM watchdog, master request) while powered."""
        if self.state in (OPERATION_ENABLED, QUICK_STOP_ACTIVE):
            self.inject_fault(ERR_SYNC)

    # -- cycle -----------------------------------------------------------------------------
    def statusword(self) -> int:
        """Return the current statusword (bit 9 remote set while the state machine runs)."""
        sw = self.state | 0x0200
        if self.state == OPERATION_ENABLED and abs(self.velocity) < 1e-3 * self.counts_per_rad:
            sw |= 0x0400
        return sw

    def tx_values(self) -> dict:
        """TxPDO values (drive units)."""
        return {
            'statusword': self.statusword(),
            'modes_of_operation_display': self.mode_display,
            'position_actual': _wrap_i32(self.position),
            'velocity_actual': max(-_I32, min(_I32 - 1, int(round(self.velocity)))),
            'torque_actual': max(-32768, min(32767, int(round(self.torque)))),
            'error_code': self.error_code,
        }

    def _command(self, cw: int) -> None:
        s = self.state
        rising_reset = bool(cw & 0x80) and not self.prev_controlword & 0x80
        if s == FAULT:
            if rising_reset and not self.fault_persistent:
                self.state = SWITCH_ON_DISABLED
                self.error_code = 0
            return
        if s == FAULT_REACTION_ACTIVE:
            return
        if s == NOT_READY:
            self.state = SWITCH_ON_DISABLED
            return
        if cw & 0x80:
            return  # fault reset bit outside FAULT: no device command (CiA 402 Table 27)
        disable_voltage = cw & 0x02 == 0
        quick_stop = cw & 0x06 == 0x02
        shutdown = cw & 0x07 == 0x06
        switch_on = cw & 0x0F == 0x07
        enable = cw & 0x0F == 0x0F
        if s == SWITCH_ON_DISABLED:
            if shutdown:
                self.state = READY_TO_SWITCH_ON
        elif s == READY_TO_SWITCH_ON:
            if switch_on or enable:
                self.state = SWITCHED_ON
            elif disable_voltage or quick_stop:
                self.state = SWITCH_ON_DISABLED
        elif s == SWITCHED_ON:
            if enable:
                self.state = OPERATION_ENABLED
            elif shutdown:
                self.state = READY_TO_SWITCH_ON
            elif disable_voltage or quick_stop:
                self.state = SWITCH_ON_DISABLED
        elif s == OPERATION_ENABLED:
            if switch_on:
                self.state = SWITCHED_ON
            elif shutdown:
                self.state = READY_TO_SWITCH_ON
            elif disable_voltage:
                self.state = SWITCH_ON_DISABLED
            elif quick_stop:
                self.state = QUICK_STOP_ACTIVE
        elif s == QUICK_STOP_ACTIVE:
            if disable_voltage:
                self.state = SWITCH_ON_DISABLED
            elif enable:
                self.state = OPERATION_ENABLED

    def step(self, rx: dict | None) -> None:
        """Advance one cycle; ``rx`` holds the RxPDO values, or None outside OP."""
        self.cycles += 1
        if rx is not None:
            self._command(rx['controlword'])
            self.prev_controlword = rx['controlword']
            if rx['modes_of_operation'] != self.mode_request:
                self.mode_request = rx['modes_of_operation']
                self._mode_countdown = self.mode_switch_cycles
        if self._mode_countdown > 0:
            self._mode_countdown -= 1
            if self._mode_countdown == 0 and self.mode_request in self.supported_modes:
                self.mode_display = self.mode_request
        if self.state == FAULT_REACTION_ACTIVE:
            self._fault_countdown -= 1
            if self._fault_countdown <= 0:
                self.state = FAULT
        dt = self.dt
        if self.state == OPERATION_ENABLED and rx is not None:
            self._record(rx)
            self._move(rx, dt)
        elif self.state in (QUICK_STOP_ACTIVE, FAULT_REACTION_ACTIVE):
            dv = self.quick_stop_decel_rad_s2 * self.counts_per_rad * dt
            v_old = self.velocity
            self.velocity = math.copysign(max(0.0, abs(self.velocity) - dv), self.velocity)
            self.position += 0.5 * (v_old + self.velocity) * dt
            self.torque = 0.0
            if self.state == QUICK_STOP_ACTIVE and self.velocity == 0.0:
                self.state = SWITCH_ON_DISABLED   # quick stop option code 2
        else:
            # Power stage off: brake holds the joint.
            self.velocity = 0.0
            self.torque = 0.0

    def _move(self, rx: dict, dt: float) -> None:
        mode = self.mode_display
        p_old = self.position
        if mode == MODE_CSP:
            a = 1.0 - math.exp(-dt / self.tau_position_s)
            self.position += (rx['target_position'] - self.position) * a
            self.velocity = (self.position - p_old) / dt
            err_rad = (rx['target_position'] - self.position) / self.counts_per_rad
            self.torque = max(-1000.0, min(1000.0, self.stiffness_permille_per_rad * err_rad))
        elif mode == MODE_CSV:
            a = 1.0 - math.exp(-dt / self.tau_velocity_s)
            v_old = self.velocity
            self.velocity += (rx['target_velocity'] - self.velocity) * a
            self.position += 0.5 * (v_old + self.velocity) * dt
            acc_rad = (self.velocity - v_old) / dt / self.counts_per_rad
            tau_nm = self.inertia_kgm2 * acc_rad + self.damping_nms * (
                self.velocity / self.counts_per_rad)
            self.torque = 1000.0 * tau_nm / self.rated_torque_nm
        elif mode == MODE_CST:
            a = 1.0 - math.exp(-dt / self.tau_torque_s)
            lim = self.max_torque_permille
            target = max(-lim, min(lim, rx['target_torque']))
            self.torque += (target - self.torque) * a
            tau_nm = self.torque * self.rated_torque_nm / 1000.0
            w = self.velocity / self.counts_per_rad
            w_new = w + dt * (tau_nm - self.damping_nms * w) / self.inertia_kgm2
            self.velocity = w_new * self.counts_per_rad
            self.position += 0.5 * (w + w_new) * dt * self.counts_per_rad
        else:
            self.velocity = 0.0
            self.torque = 0.0
