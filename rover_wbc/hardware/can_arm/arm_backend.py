"""The bus-agnostic interface between the hardware bridge node and an arm backend."""

from __future__ import annotations

import abc
from collections.abc import Mapping

import numpy as np

from rover_wbc.hardware.can_arm.arm_states import ArmStates


class ArmBackend(abc.ABC):
    """Torque interface to the six arm joints, whatever carries it.

    Life cycle: :meth:`start` (bring-up, then a cycle thread at the backend's
    own rate), any number of :meth:`write` and :meth:`read` calls from other
    threads, :meth:`stop`. After a fault the backend holds the arm in its safe
    mode, :meth:`write` raises :class:`~rover_wbc.exceptions.BusFaultError`,
    and only :meth:`reset` (explicit) brings it back.
    """

    @abc.abstractmethod
    def start(self) -> None:
        """Bring the drives up to torque control and start the cycle."""

    @abc.abstractmethod
    def stop(self) -> None:
        """Hold the arm in its safe mode, stop the cycle and close the buses."""

    @abc.abstractmethod
    def reset(self) -> None:
        """Clear the faults and bring the drives up again (explicit operator action)."""

    @abc.abstractmethod
    def read(self) -> ArmStates:
        """Return the latest joint positions, velocities, efforts and faults."""

    @abc.abstractmethod
    def write(self, torques_nm: np.ndarray | Mapping[str, float]) -> None:
        """Set the joint torque command, Nm.

        Args:
            torques_nm: Shape (6,) in ARM_JOINTS order, or a mapping from each
                of the six joint names to its torque.
        """
