"""What the closed-loop runner needs from a simulated rover, and the ground truth it reports.

:class:`ExperimentPlant` is the abstract base the runner drives; an adapter
per simulator implements it (:mod:`rover_wbc.experiments.mujoco_plant` for
the MuJoCo rover of sim_bridge). The measured state is what the controller
sees (wheel odometry for the platform, as on the LRU2 in the paper, with
the simulator's sensor noise); :class:`GroundTruth` is what the experiments are scored on.
"""

from __future__ import annotations

import abc
import dataclasses

import numpy as np

from rover_wbc.exceptions import check_matrix, check_vector
from rover_wbc.robot_state import RobotState, WholeBodyCommand


@dataclasses.dataclass(frozen=True)
class GroundTruth:
    """The simulator's true pose of platform and end effector.

    Attributes:
        xi_world_base: Platform pose (x, y, θ) in the world frame, (3,), m and rad
            (θ is the yaw of base_link).
        T_world_ee: End-effector pose (4, 4) in the world frame.
        v_body_base: Platform twist (vx, vy, ω) in base_link axes, (3,), m/s and rad/s.
    """

    xi_world_base: np.ndarray
    T_world_ee: np.ndarray
    v_body_base: np.ndarray

    def __post_init__(self) -> None:
        """Validate shapes; store read-only copies."""
        object.__setattr__(
            self, 'xi_world_base', check_vector('xi_world_base', self.xi_world_base, 3)
        )
        object.__setattr__(self, 'T_world_ee', check_matrix('T_world_ee', self.T_world_ee, (4, 4)))
        object.__setattr__(self, 'v_body_base', check_vector('v_body_base', self.v_body_base, 3))


class ExperimentPlant(abc.ABC):
    """A simulated rover as the closed-loop runner sees it.

    Time advances only in :meth:`step`, by :attr:`dt`. Frames: the odometry
    frame coincides with the world frame at :meth:`reset`.
    """

    @property
    @abc.abstractmethod
    def dt(self) -> float:
        """Control period, s (one :meth:`step`)."""

    @property
    @abc.abstractmethod
    def time(self) -> float:
        """Simulated time, s."""

    @abc.abstractmethod
    def reset(self) -> RobotState:
        """Put the rover at its configured start, at rest, time 0; return the measured state."""

    @abc.abstractmethod
    def measure(self) -> RobotState:
        """Return the state the controller sees (odometry-based platform pose, with noise)."""

    @abc.abstractmethod
    def truth(self) -> GroundTruth:
        """Return the ground-truth platform and end-effector poses."""

    @abc.abstractmethod
    def apply(self, command: WholeBodyCommand) -> None:
        """Set the actuator commands used until the next call."""

    @abc.abstractmethod
    def set_wrench(self, target: str, wrench_world: np.ndarray) -> None:
        """Apply an external wrench (force, torque) (6,) in world axes on 'base' or 'ee'."""

    @abc.abstractmethod
    def step(self) -> None:
        """Advance the simulation by :attr:`dt`."""

    def describe(self) -> dict:
        """Return a JSON-friendly description of the plant (terrain, parameters)."""
        return {'plant': type(self).__name__}
