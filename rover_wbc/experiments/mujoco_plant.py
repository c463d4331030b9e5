"""The MuJoCo rover of sim_bridge as an :class:`ExperimentPlant`.

A thin adapter over :class:`sim_bridge.rover_plant.RoverPlant`: the measured
state is the plant's odometry-based :meth:`~RoverPlant.robot_state` (the
controller sees what a bridge would give it), the ground truth comes from
:meth:`~RoverPlant.state`, and the runner's per-cycle wrenches become
one-period :meth:`~RoverPlant.apply_wrench` calls. An optional payload is
added to the last arm link of the MuJoCo model only, so the controller's
model does not know it.
"""

from __future__ import annotations

import mujoco
import numpy as np

from rover_wbc.description import RobotDescription
from rover_wbc.exceptions import ConfigError, check_vector
from rover_wbc.experiments.experiment_plant import ExperimentPlant, GroundTruth
from rover_wbc.names import BASE_FRAME, EE_FRAME
from rover_wbc.robot_state import RobotState, WholeBodyCommand
from sim_bridge.plant_config import PlantConfig
from sim_bridge.rover_plant import RoverPlant

PAYLOAD_BODY = 'j2n6s300_link_6'
"""MuJoCo body that carries an added payload (the arm's last link, holding the hand)."""

_WRENCH_BODIES = {'base': BASE_FRAME, 'ee': EE_FRAME}


class MujocoExperimentPlant(ExperimentPlant):
    """Adapter of :class:`RoverPlant` for the closed-loop runner.

    Args:
        description: Robot description the MuJoCo model is built from (the
            controller's, so both share one URDF).
        config: Plant configuration (terrain, noise, seed, start pose).
        payload_mass: Mass added at the centre of mass of
            :data:`PAYLOAD_BODY`, kg (its inertia is scaled by the same
            mass ratio); 0 for none.

    Raises:
        ConfigError: On a negative payload or a bad configuration.
    """

    def __init__(
        self, description: RobotDescription, config: PlantConfig, payload_mass: float = 0.0
    ) -> None:
        self._plant = RoverPlant(description, config)
        payload_mass = float(payload_mass)
        if not np.isfinite(payload_mass) or payload_mass < 0.0:
            raise ConfigError(f'payload_mass: expected >= 0 kg, got {payload_mass}')
        self._payload = payload_mass
        if payload_mass > 0.0:
            m = self._plant.model
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, PAYLOAD_BODY)
            if b < 0:
                raise ConfigError(f'payload: no body {PAYLOAD_BODY!r} in the MuJoCo model')
            ratio = (m.body_mass[b] + payload_mass) / m.body_mass[b]
            m.body_mass[b] += payload_mass
            m.body_inertia[b] *= ratio
        self._dt = self._plant.control_period
        self._wrench = {'base': np.zeros(6), 'ee': np.zeros(6)}
        self._z0 = 0.0

    @property
    def rover_plant(self) -> RoverPlant:
        """The wrapped plant."""
        return self._plant

    @property
    def dt(self) -> float:
        """Control period, s."""
        return self._dt

    @property
    def time(self) -> float:
        """Simulated time, s."""
        return self._plant.time

    def reset(self) -> RobotState:
        """Reset to the configured start (the plant settles on the ground first)."""
        self._plant.reset()
        for w in self._wrench.values():
            w[:] = 0.0
        self._z0 = float(self._plant.state().T_world_base[2, 3])
        return self._plant.robot_state('odometry')

    def measure(self) -> RobotState:
        """Odometry-based state with the plant's sensor noise."""
        return self._plant.robot_state('odometry')

    def truth(self) -> GroundTruth:
        """Ground-truth platform pose, body twist and end-effector pose.

        The end-effector pose is expressed in the controller's odom convention:
        world x, y axes (the odometry starts at the true planar pose) with z
        measured from the height of base_link at the reset (the controller's
        planar model has base_link at z = 0). Chassis sinkage, pitch and roll
        after the reset therefore count as end-effector error, as they would
        on the rover.
        """
        s = self._plant.state()
        T_world_ee = np.array(s.T_world_ee)
        T_world_ee[2, 3] -= self._z0
        return GroundTruth(
            xi_world_base=s.pose_planar,
            T_world_ee=T_world_ee,
            v_body_base=np.array([s.twist_base[0], s.twist_base[1], s.twist_base[5]]),
        )

    def apply(self, command: WholeBodyCommand) -> None:
        """Send the command to the steering servos, drives and arm."""
        self._plant.set_command(command)

    def set_wrench(self, target: str, wrench_world) -> None:
        """Apply ``wrench_world`` (force, torque; N, Nm; world axes) on 'base' or 'ee'.

        Raises:
            ConfigError: On an unknown target.
        """
        if target not in _WRENCH_BODIES:
            raise ConfigError(f'wrench target: expected one of {sorted(_WRENCH_BODIES)}, got '
                              f'{target!r}')
        self._wrench[target] = np.array(check_vector('wrench_world', wrench_world, 6))

    def step(self) -> None:
        """Advance one control period with the held command and the current wrenches."""
        p = self._plant
        p.clear_wrenches()
        for target, w in self._wrench.items():
            if w.any():
                p.apply_wrench(_WRENCH_BODIES[target], w[:3], w[3:], self._dt)
        p.step()

    def describe(self) -> dict:
        """Plant, terrain and noise parameters of the run."""
        cfg = self._plant.config
        return {
            'plant': 'sim_bridge.RoverPlant (MuJoCo)',
            'terrain': self._plant.terrain.to_dict(),
            'payload_mass_kg': self._payload,
            'noise_joint_position_rad': cfg.noise_joint_position,
            'noise_joint_velocity_rad_s': cfg.noise_joint_velocity,
            'seed': cfg.seed,
            'physics_timestep_s': cfg.physics_timestep,
            'steering_bandwidth_hz': cfg.steering_bandwidth,
        }
