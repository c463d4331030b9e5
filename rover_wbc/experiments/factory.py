"""Builds what a run needs: the controller from a gain preset, the plant, a reference file.

The gain presets are the ROS 2 parameter files config/exp1.yaml,
config/exp2.yaml and config/exp3.yaml (Table 1 of the paper), read with
:func:`rover_wbc.controller_config.load_parameter_file`, so the experiments
and the ROS node use the very same numbers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from rover_wbc.config_files import config_path  # noqa: F401 - part of this module's API
from rover_wbc.controller_config import ControllerConfig, load_parameter_file
from rover_wbc.description import RobotDescription
from rover_wbc.exceptions import ConfigError
from rover_wbc.experiments.experiment import RunOptions
from rover_wbc.experiments.mujoco_plant import MujocoExperimentPlant
from rover_wbc.robot_state import RobotState

SENSOR_NOISE_AT_SCALE_1 = {
    'noise_joint_position': 1e-4,
    'noise_joint_velocity': 2e-3,
    'noise_joint_effort': 0.05,
}
"""Standard deviations (rad, rad/s, Nm) of the simulator's joint sensor noise at
``noise_scale = 1`` (encoder-like; the wheel-rate noise also enters the odometry)."""


def trajectory_kind(path) -> str:
    """Return the ``type`` ('task' or 'joint') of a trajectory YAML file.

    Raises:
        ConfigError: If the file cannot be read or has no valid type.
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding='utf-8'))
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f'{path}: cannot read trajectory file: {exc}') from exc
    kind = doc.get('type') if isinstance(doc, dict) else None
    if kind not in ('task', 'joint'):
        raise ConfigError(f"{path}: 'type' must be task or joint, got {kind!r}")
    return kind


def controller_parameters(config_file: str, options: RunOptions) -> dict:
    """Return the flat controller parameters of a run: preset, then the run's changes.

    ``platform_mode`` is the run's; ``control_mode`` follows a trajectory
    file's type when one is given; ``options.config_overrides`` come last.
    """
    params = load_parameter_file(config_path(config_file))
    params['platform_mode'] = options.platform_mode
    if options.trajectory_file is not None:
        params['control_mode'] = trajectory_kind(options.trajectory_file)
    params.update(options.config_overrides)
    return params


def build_controller(config_file: str, options: RunOptions, description=None):
    """Return ``(controller, model, parameters)`` for a run.

    Args:
        config_file: Gain preset in config/ (e.g. 'exp2.yaml').
        options: The run's options (platform mode, overrides, trajectory file).
        description: Robot description (default: ``RobotDescription.default()``).

    Returns:
        The :class:`~rover_wbc.whole_body_controller.WholeBodyController`, its
        :class:`~rover_wbc.whole_body_model.WholeBodyModel`, and the complete
        validated parameters as a flat dict (``ControllerConfig.to_parameters``).

    Raises:
        ConfigError: On an invalid preset or override.
    """
    from rover_wbc.whole_body_controller import WholeBodyController
    from rover_wbc.whole_body_model import WholeBodyModel

    config = ControllerConfig.from_parameters(
        controller_parameters(config_file, options), strict=False
    )
    description = RobotDescription.default() if description is None else description
    model = WholeBodyModel(description)
    controller = WholeBodyController(model, config)
    return controller, model, config.to_parameters()


def build_plant(description: RobotDescription, options: RunOptions) -> MujocoExperimentPlant:
    """Return the MuJoCo plant of a run (terrain, seed, noise, payload, drive mode).

    Raises:
        ConfigError: On an unknown terrain or bad overrides.
    """
    from sim_bridge.plant_config import PlantConfig
    from sim_bridge.terrain import terrain_from_name

    terrain = terrain_from_name(options.terrain)
    if options.terrain_overrides:
        terrain = terrain.replace(**options.terrain_overrides)
    noise = {k: v * options.noise_scale for k, v in SENSOR_NOISE_AT_SCALE_1.items()}
    config = PlantConfig(
        terrain=terrain,
        seed=int(options.seed),
        drive_mode=options.platform_mode,
        **noise,
    )
    return MujocoExperimentPlant(description, config, payload_mass=options.payload_mass)


def load_reference(path, state: RobotState, model, params: dict, t0: float):
    """Load a trajectory file, placing relative files at the measured start.

    Args:
        path: Trajectory YAML file (docs/trajectories.md).
        state: Measured state after the reset.
        model: The controller's whole-body model (for the end-effector start pose).
        params: Controller parameters (for the null-space joints).
        t0: Added to the file's waypoint times, s.

    Raises:
        TrajectoryError: If the file is invalid.
    """
    from rover_wbc.trajectories.trajectory_yaml import load_trajectory_yaml

    model.update(state.q, state.q_dot)
    joints = params.get('task.null_space_joints', (4, 5, 6))
    q_y = np.array([state.q[2 + int(j)] for j in joints])
    return load_trajectory_yaml(
        path, start_pose=np.array(model.T_odom_ee), start_q=state.q, start_q_y=q_y, t0=t0
    )


def reference_end_time(path, t0: float) -> float:
    """Return the end time (s) of a trajectory file started at ``t0``.

    Relative files are placed at a nominal start (identity pose, zero
    coordinates) just to read their timing.

    Raises:
        TrajectoryError: If the file is invalid.
    """
    from rover_wbc.trajectories.trajectory_yaml import load_trajectory_yaml

    data = yaml.safe_load(Path(path).read_text(encoding='utf-8'))
    k = len(data.get('null_space_joints', (4, 5, 6))) if isinstance(data, dict) else 3
    traj = load_trajectory_yaml(path, start_pose=np.eye(4), start_q=np.zeros(9),
                                start_q_y=np.zeros(k), t0=t0)
    return float(traj.end_time)
