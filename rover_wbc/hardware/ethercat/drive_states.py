"""Values the EtherCAT master hands to its caller: drive states, faults, command reports."""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from rover_wbc.exceptions import ConfigError
from rover_wbc.hardware.cia402 import ModeOfOperation, PowerState
from rover_wbc.names import DRIVE_JOINTS, STEER_JOINTS


class WheelMode(enum.Enum):
    """How the wheel drives are commanded."""

    TORQUE = 'torque'
    """Cyclic synchronous torque (CST): wheel values are joint torques in Nm."""
    VELOCITY = 'velocity'
    """Cyclic synchronous velocity (CSV): wheel values are joint rates in rad/s."""

    @property
    def mode_of_operation(self) -> ModeOfOperation:
        """The CiA 402 mode of operation of this wheel mode."""
        return ModeOfOperation.CST if self is WheelMode.TORQUE else ModeOfOperation.CSV

    @classmethod
    def parse(cls, value) -> WheelMode:
        """Return ``value`` as a WheelMode (accepts the enum, 'torque', 'velocity', CST, CSV).

        Raises:
            ConfigError: If ``value`` names no wheel mode.
        """
        if isinstance(value, WheelMode):
            return value
        if value in (ModeOfOperation.CST, 'torque', 'cst'):
            return cls.TORQUE
        if value in (ModeOfOperation.CSV, 'velocity', 'csv'):
            return cls.VELOCITY
        raise ConfigError(f"wheel mode must be 'torque' or 'velocity', got {value!r}")


@dataclasses.dataclass(frozen=True)
class BusFault:
    """Why the bus is in its fault state.

    Attributes:
        device: Name of the device at fault (a joint name, or the interface
            name when no single device can be blamed).
        reason: Human-readable cause, with the numbers (working counter, error code).
        cycle: Bus cycle number at which the fault was declared.
    """

    device: str
    reason: str
    cycle: int


@dataclasses.dataclass(frozen=True)
class DriveStatus:
    """The CiA 402 status of one drive in one cycle.

    Attributes:
        name: Joint name.
        power_state: Decoded power state (None if never received or undecodable).
        statusword: Raw statusword (0x6041).
        mode_display: Mode of operation the drive displays (0x6061).
        error_code: CiA 402 error code (0x603F) if mapped, else 0.
    """

    name: str
    power_state: PowerState | None
    statusword: int
    mode_display: int
    error_code: int


@dataclasses.dataclass(frozen=True)
class DriveStates:
    """Everything :meth:`EtherCatMaster.read` learnt in one bus cycle.

    Arrays are read-only float64 of shape (8,), in the order of :attr:`names`
    (STEER_JOINTS then DRIVE_JOINTS, i.e. fl, fr, rl, rr each).

    Attributes:
        names: Joint names of the array entries.
        position: Joint positions in rad (wheel positions unwrapped, continuous).
        velocity: Joint velocities in rad/s.
        effort: Joint torques in Nm.
        drives: Per-drive CiA 402 status, in the order of ``names``.
        wheel_mode: Wheel mode in effect (displayed by all four wheel drives).
        mode_switch_pending: True while the wheels are switching mode.
        enabled: True if every drive is in OPERATION_ENABLED.
        quick_stop: True while a quick stop is latched (see EtherCatMaster.quick_stop).
        fault: The bus fault, or None.
        wkc: Working counter of this cycle (negative: no frame came back).
        wkc_ok: True if ``wkc`` was the expected one; if False the values
            are those of the last good cycle.
        cycle: Bus cycle number (counts from 0 at bring-up).
        stamp_s: time.monotonic() when the frame came back, s.
    """

    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    drives: tuple[DriveStatus, ...]
    wheel_mode: WheelMode
    mode_switch_pending: bool
    enabled: bool
    quick_stop: bool
    fault: BusFault | None
    wkc: int
    wkc_ok: bool
    cycle: int
    stamp_s: float

    @property
    def steer_positions(self) -> np.ndarray:
        """Steering angles in rad, shape (4,), STEER_JOINTS order."""
        return self.position[:4]

    @property
    def wheel_velocities(self) -> np.ndarray:
        """Wheel rates in rad/s, shape (4,), DRIVE_JOINTS order."""
        return self.velocity[4:]

    def drive(self, name: str) -> DriveStatus:
        """Return the status of the drive of joint ``name``.

        Raises:
            ConfigError: If there is no such joint.
        """
        for d in self.drives:
            if d.name == name:
                return d
        raise ConfigError(f'no drive for joint {name!r}')


JOINT_ORDER = STEER_JOINTS + DRIVE_JOINTS
"""Order of the joints in DriveStates arrays."""


@dataclasses.dataclass(frozen=True)
class CommandReport:
    """What :meth:`EtherCatMaster.write` did with a command.

    Attributes:
        applied: False if nothing was staged (quick stop latched).
        clamped: Joint names whose value was limited (position range, rate,
            velocity or torque limit) before it was staged.
        mode_switch_pending: True while a requested wheel-mode switch has not
            been confirmed by all four wheel drives (wheel targets are zero meanwhile).
    """

    applied: bool
    clamped: tuple[str, ...]
    mode_switch_pending: bool
