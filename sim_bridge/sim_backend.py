"""The MuJoCo rover as a :class:`~rover_wbc.bridge.robot_backend.RobotBackend`.

:class:`SimBackend` wraps a :class:`~sim_bridge.rover_plant.RoverPlant`:
``read()`` converts the plant's measurements into the bridge's values
(wheel odometry as ``odom``, the true base pose and twist as
``ground_truth``), ``write()``/``safe_stop()`` forward to the plant and
``cycle()`` simulates one control period.

Time: the backend's clock counts control periods as an integer, so stamps
are exact multiples of the period in nanoseconds. :meth:`SimBackend.reset`
restores the plant's start state but keeps the clock running forward (no
backward jump of /clock for nodes on simulation time).
"""

from __future__ import annotations

from rover_wbc.bridge.backend_state import BackendState, JointStateSample, OdometrySample
from rover_wbc.bridge.robot_backend import RobotBackend
from rover_wbc.exceptions import ConfigError
from rover_wbc.robot_state import WholeBodyCommand
from sim_bridge.plant_state import PlantState
from sim_bridge.rover_plant import RoverPlant
from sim_bridge.terrain import Terrain


class SimBackend(RobotBackend):
    """Robot backend on the simulated rover.

    Args:
        plant: The plant to drive (default: ``RoverPlant()``).

    Raises:
        ConfigError: If ``plant`` is not a RoverPlant.
    """

    def __init__(self, plant: RoverPlant | None = None) -> None:
        """Wrap ``plant``; the clock starts at the plant's current time."""
        plant = RoverPlant() if plant is None else plant
        if not isinstance(plant, RoverPlant):
            raise ConfigError(f'plant: expected a RoverPlant, got {type(plant).__name__}')
        self._plant = plant
        self._period_ns = int(round(plant.control_period * 1e9))
        self._offset_steps = 0

    @property
    def plant(self) -> RoverPlant:
        """The simulated rover."""
        return self._plant

    @property
    def period(self) -> float:
        """Control period, s."""
        return self._plant.control_period

    @property
    def steps(self) -> int:
        """Control periods simulated since construction (across resets)."""
        return self._offset_steps + self._plant.step_count

    @property
    def time_ns(self) -> int:
        """Simulation time, integer ns (monotonic across resets)."""
        return self.steps * self._period_ns

    @property
    def time(self) -> float:
        """Simulation time, s (monotonic across resets)."""
        return self.time_ns * 1e-9

    @property
    def safe_stopped(self) -> bool:
        """True while the plant executes the safe stop."""
        return self._plant.safe_stopped

    def read(self, with_ground_truth: bool = True) -> BackendState:
        """Return the joint sample, wheel odometry and (optionally) ground truth of now.

        Args:
            with_ground_truth: Include the true base pose and twist (skip it
                to save time when it is not published).
        """
        return self.state_from_plant(self._plant.state(), self.time, with_ground_truth)

    @staticmethod
    def state_from_plant(
        s: PlantState, stamp: float, with_ground_truth: bool = True
    ) -> BackendState:
        """Convert a plant snapshot into the bridge's values, stamped ``stamp`` (s)."""
        est = s.odometry
        odom = OdometrySample.planar(
            stamp,
            est.pose_odom,
            est.twist_body,
            pose_covariance=est.pose_covariance,
            twist_covariance=est.twist_covariance,
        )
        truth = None
        if with_ground_truth:
            truth = OdometrySample(
                stamp=stamp, T_parent_base=s.T_world_base, twist_base=s.twist_base
            )
        joints = JointStateSample(
            stamp=stamp,
            position=s.joint_position,
            velocity=s.joint_velocity,
            effort=s.joint_effort,
        )
        return BackendState(joints=joints, odom=odom, ground_truth=truth)

    def write(self, command: WholeBodyCommand) -> None:
        """Apply ``command`` (held until replaced).

        Raises:
            ConfigError: If ``command`` is not a WholeBodyCommand.
        """
        self._plant.set_command(command)

    def safe_stop(self) -> None:
        """Steering holds, drives zero, arm holds (see :meth:`RoverPlant.safe_stop`)."""
        self._plant.safe_stop()

    def cycle(self) -> None:
        """Simulate one control period."""
        self._plant.step()

    def reset(self, **kwargs) -> None:
        """Reset the plant (arguments as :meth:`RoverPlant.reset`); the clock keeps running.

        The time of the reset state is one period after the last sample.
        """
        self._offset_steps += self._plant.step_count + 1
        self._plant.reset(**kwargs)

    def apply_wrench(self, frame: str, force_world, torque_world, duration: float) -> None:
        """Apply an external wrench (see :meth:`RoverPlant.apply_wrench`)."""
        self._plant.apply_wrench(frame, force_world, torque_world, duration)

    def set_terrain(self, terrain: Terrain) -> None:
        """Change the terrain (see :meth:`RoverPlant.set_terrain`)."""
        self._plant.set_terrain(terrain)
