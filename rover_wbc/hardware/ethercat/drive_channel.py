"""One drive's process data: PDO packing, SI scaling, limits and position unwrapping."""

from __future__ import annotations

import math
import struct

from rover_wbc.hardware.cia402 import CMD_DISABLE_VOLTAGE, Cia402Drive, ModeOfOperation
from rover_wbc.hardware.ethercat.bus_config import STEERING, SlaveConfig

_I32_SPAN = 2**32


class DriveChannel:
    """Process-data codec and command state of one CiA 402 drive.

    Targets are staged in drive units (counts, counts/s, per mille) by the
    ``set_*`` methods, which apply the joint's limits first; :meth:`pack`
    builds the RxPDO image; :meth:`unpack` decodes a TxPDO image into SI
    values. Not thread-safe; one per slave, owned by the master.

    Attributes:
        config: The slave's configuration.
        cia402: Power state machine helper.
        mode: Mode of operation requested (0x6060).
        position_rad, velocity_rad_s, torque_nm: Last decoded actuals (SI).
        statusword, mode_display, error_code: Last decoded raw values.
        target_position_counts: Staged CSP target.
        target_velocity_counts: Staged CSV target.
        target_torque_permille: Staged CST target.
    """

    def __init__(self, config: SlaveConfig, period_s: float) -> None:
        """Create the channel with zero targets and the configured start-up mode."""
        self.config = config
        self.period_s = period_s
        self.cia402 = Cia402Drive(config.name)
        self.mode = config.mode
        self._rx_fmt, self._rx_names = config.rx.struct_format()
        self._tx_fmt, self._tx_names = config.tx.struct_format()
        self._rx_struct = struct.Struct(self._rx_fmt)
        self._tx_struct = struct.Struct(self._tx_fmt)
        self.rx_size = config.rx.size
        self.tx_size = config.tx.size
        self.target_position_counts = 0
        self.target_velocity_counts = 0
        self.target_torque_permille = 0
        self.controlword = CMD_DISABLE_VOLTAGE
        self.statusword = 0
        self.mode_display = 0
        self.error_code = 0
        self.position_rad = 0.0
        self.velocity_rad_s = 0.0
        self.torque_nm = 0.0
        self._raw_position = None
        self._unwrapped_counts = 0.0
        sc = config.scaling
        lim = config.limits
        self._pmin_counts = None
        self._pmax_counts = None
        if config.role == STEERING:
            a, b = sc.position_to_counts(lim.position_min_rad), sc.position_to_counts(
                lim.position_max_rad)
            self._pmin_counts, self._pmax_counts = min(a, b), max(a, b)

    # -- decode ----------------------------------------------------------------------------
    def unpack(self, image: bytes) -> None:
        """Decode a TxPDO image into the raw and SI attributes.

        Raises:
            struct.error: If the image has the wrong size.
        """
        vals = dict(zip(self._tx_names, self._tx_struct.unpack(image), strict=True))
        self.statusword = vals['statusword']
        self.mode_display = vals['modes_of_operation_display']
        self.error_code = vals.get('error_code', 0)
        raw = vals['position_actual']
        if self._raw_position is None:
            self._unwrapped_counts = float(raw)
        else:
            delta = (raw - self._raw_position + _I32_SPAN // 2) % _I32_SPAN - _I32_SPAN // 2
            self._unwrapped_counts += delta
        self._raw_position = raw
        sc = self.config.scaling
        self.position_rad = sc.counts_to_position(self._unwrapped_counts)
        self.velocity_rad_s = sc.counts_to_velocity(vals['velocity_actual'])
        self.torque_nm = sc.permille_to_torque(vals['torque_actual'])

    def actual_position_counts(self) -> int:
        """Last raw position actual in counts (int32, as the drive reports it)."""
        return 0 if self._raw_position is None else self._raw_position

    # -- encode ----------------------------------------------------------------------------
    def pack(self) -> bytes:
        """Return the RxPDO image with the current controlword, mode and targets."""
        vals = {
            'controlword': self.controlword,
            'modes_of_operation': int(self.mode),
            'target_position': self.target_position_counts,
            'target_velocity': self.target_velocity_counts,
            'target_torque': self.target_torque_permille,
        }
        return self._rx_struct.pack(*(vals[n] for n in self._rx_names))

    def hold(self) -> None:
        """Stage the safe targets: position = actual, velocity = torque = 0."""
        self.target_position_counts = self.actual_position_counts()
        self.target_velocity_counts = 0
        self.target_torque_permille = 0

    def set_position(self, position_rad: float) -> bool:
        """Stage a CSP target in rad; return True if it was limited.

        The target is clamped to the position range, then its change from the
        previously staged target to ``velocity_max_rad_s * period``.
        """
        sc = self.config.scaling
        counts = sc.position_to_counts(position_rad)
        clamped = False
        if self._pmin_counts is not None:
            if counts < self._pmin_counts:
                counts, clamped = self._pmin_counts, True
            elif counts > self._pmax_counts:
                counts, clamped = self._pmax_counts, True
        max_step = math.floor(self.config.limits.velocity_max_rad_s * self.period_s
                              * sc.counts_per_rad)
        step = counts - self.target_position_counts
        if step > max_step:
            counts, clamped = self.target_position_counts + max_step, True
        elif step < -max_step:
            counts, clamped = self.target_position_counts - max_step, True
        self.target_position_counts = counts
        self.target_velocity_counts = 0
        self.target_torque_permille = 0
        return clamped

    def set_velocity(self, velocity_rad_s: float) -> bool:
        """Stage a CSV target in rad/s; return True if it was limited."""
        vmax = self.config.limits.velocity_max_rad_s
        v = min(max(velocity_rad_s, -vmax), vmax)
        counts = self.config.scaling.velocity_to_counts(v)
        lim = math.floor(vmax * self.config.scaling.counts_per_rad)
        counts = min(max(counts, -lim), lim)
        self.target_velocity_counts = counts
        self.target_torque_permille = 0
        self.target_position_counts = self.actual_position_counts()
        return v != velocity_rad_s

    def set_torque(self, torque_nm: float) -> bool:
        """Stage a CST target in Nm; return True if it was limited.

        Besides the torque limit, a torque that would accelerate the joint
        further while it turns at or above ``velocity_max_rad_s`` is set to zero.
        """
        tmax = self.config.limits.torque_max_nm
        t = min(max(torque_nm, -tmax), tmax)
        if abs(self.velocity_rad_s) >= self.config.limits.velocity_max_rad_s and \
                t * self.velocity_rad_s > 0.0:
            t = 0.0
        pm = self.config.scaling.torque_to_permille(t)
        lim = math.floor(tmax * 1000.0 / self.config.scaling.rated_torque_nm)
        pm = min(max(pm, -lim), lim)
        self.target_torque_permille = pm
        self.target_velocity_counts = 0
        self.target_position_counts = self.actual_position_counts()
        return t != torque_nm

    @property
    def in_mode(self) -> bool:
        """True if the drive displays the requested mode of operation."""
        return self.mode_display == int(self.mode)

    def request_mode(self, mode: ModeOfOperation) -> None:
        """Request a mode of operation (targets become zero / hold)."""
        self.mode = mode
        self.hold()
