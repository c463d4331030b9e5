"""Abstract robot backend: what a bridge node needs from the simulator or the hardware.

A backend owns the robot (the MuJoCo plant, or the EtherCAT and CAN buses) and
offers four operations, called by one thread (the bridge node's executor):

* :meth:`RobotBackend.read` returns the latest measurements
  (:class:`~rover_wbc.bridge.backend_state.BackendState`);
* :meth:`RobotBackend.write` hands over a complete, validated
  :class:`~rover_wbc.robot_state.WholeBodyCommand`, held until replaced;
* :meth:`RobotBackend.safe_stop` replaces the command by the safe stop
  (steering holding, drives at zero torque or zero rate, arm in a safe hold),
  held until the next :meth:`write`;
* :meth:`RobotBackend.cycle` runs one control period: a simulator integrates
  its physics over :attr:`RobotBackend.period`; a hardware backend exchanges
  one cycle of process data (or returns at once if its bus runs on its own
  thread).

Typical loop of a bridge (see :class:`rover_wbc.bridge.bridge_node.BridgeNode`)::

    state = backend.read()            # publish joint_states, odom
    if watchdog.check(now).ok:
        backend.write(command)
    else:
        backend.safe_stop()
    backend.cycle()
"""

from __future__ import annotations

import abc

from rover_wbc.bridge.backend_state import BackendState
from rover_wbc.names import ALL_JOINTS
from rover_wbc.robot_state import WholeBodyCommand


class RobotBackend(abc.ABC):
    """Interface shared by the MuJoCo and the hardware backends (see module docstring)."""

    joint_names = ALL_JOINTS
    """Names of the joints a backend reports, in this order (class constant)."""

    @property
    @abc.abstractmethod
    def period(self) -> float:
        """Control period of :meth:`cycle`, s."""

    @property
    @abc.abstractmethod
    def time(self) -> float:
        """The backend's time of the latest sample, s (simulation time or bus time)."""

    @abc.abstractmethod
    def read(self) -> BackendState:
        """Return the latest measurements (joint sample, wheel odometry, ground truth if any)."""

    @abc.abstractmethod
    def write(self, command: WholeBodyCommand) -> None:
        """Apply a complete command until the next :meth:`write` or :meth:`safe_stop`.

        Raises:
            ConfigError: If ``command`` is not a WholeBodyCommand.
        """

    @abc.abstractmethod
    def safe_stop(self) -> None:
        """Apply the safe stop (steering holds, drives zero, arm safe hold) until a write."""

    @abc.abstractmethod
    def cycle(self) -> None:
        """Run one control period (simulate it, or exchange one cycle of process data)."""

    @property
    def safe_stopped(self) -> bool:
        """True while the safe stop is applied (backends should override)."""
        return False

    def close(self) -> None:  # noqa: B027 - optional hook, empty by default
        """Release the robot (stop threads, close buses); the default does nothing."""

    def __enter__(self) -> RobotBackend:
        """Return self (use ``with backend:`` to close it reliably)."""
        return self

    def __exit__(self, *exc) -> None:
        """Close the backend."""
        self.close()
