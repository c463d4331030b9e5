"""The bus-agnostic interface between the hardware bridge node and the wheel-module drives."""

from __future__ import annotations

import abc

from rover_wbc.hardware.ethercat.drive_states import BusFault, CommandReport, DriveStates


class WheelBackend(abc.ABC):
    """Four steering drives (position) and four wheel drives (torque or rate), on any bus.

    Life cycle: :meth:`open` (bring-up until every drive is enabled), then once
    per control cycle :meth:`read` followed by :meth:`write`, from one thread;
    :meth:`close` at the end. After a fault the backend sends only its safe
    targets (steering holds, wheels zero torque or rate), :meth:`write` raises
    :class:`~rover_wbc.exceptions.BusFaultError` naming the device, and only
    :meth:`reset_fault` (explicit) brings the drives back. Arrays are in the
    order of rover_wbc.names STEER_JOINTS and DRIVE_JOINTS; units rad, rad/s, Nm.
    """

    @abc.abstractmethod
    def open(self) -> None:
        """Bring the bus up and every drive to its enabled state."""

    @abc.abstractmethod
    def close(self) -> None:
        """Disable the drives and release the bus."""

    @abc.abstractmethod
    def read(self) -> DriveStates:
        """Run one cycle and return the drives' states (bus problems appear as ``fault``)."""

    @abc.abstractmethod
    def write(self, steer_positions, wheel_mode, wheel_values) -> CommandReport:
        """Limit and stage the next command.

        Args:
            steer_positions: Steering angles, rad, shape (4,).
            wheel_mode: WheelMode (or 'torque' / 'velocity').
            wheel_values: Wheel torques in Nm or rates in rad/s, shape (4,).
        """

    @abc.abstractmethod
    def quick_stop(self) -> None:
        """Latch the safe targets (steering holds, wheels zero) until :meth:`resume`."""

    @abc.abstractmethod
    def resume(self) -> None:
        """Leave a latched quick stop."""

    @abc.abstractmethod
    def reset_fault(self, timeout_s: float | None = None) -> None:
        """Clear the fault state (explicit operator action); raise if the device stays down."""

    @property
    @abc.abstractmethod
    def fault(self) -> BusFault | None:
        """The current fault, or None."""
