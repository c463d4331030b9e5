"""Abstract base of the paper's experiments and the values a run takes and gives.

An :class:`Experiment` knows its gain preset (config/expN.yaml, Table 1),
its reference trajectory, its pushes, how it is scored and which figures it
draws. :meth:`Experiment.run` builds the controller and the MuJoCo plant
(:mod:`rover_wbc.experiments.factory`), runs the closed loop
(:mod:`rover_wbc.experiments.runner`) and returns a :class:`RunResult`.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
import dataclasses
import math
from pathlib import Path
import sys

from rover_wbc.exceptions import ConfigError
from rover_wbc.experiments.disturbance import DisturbanceSchedule
from rover_wbc.experiments.run_log import RunLog
from rover_wbc.robot_state import RobotState

PLATFORM_MODES = ('torque', 'velocity')
"""Platform interfaces (paper Sec. III.A.3)."""
TERRAINS = ('rigid', 'soil')
"""Terrain presets of the simulator (sim_bridge.terrain)."""


@dataclasses.dataclass(frozen=True)
class RunOptions:
    """How one run of an experiment is set up.

    Attributes:
        platform_mode: 'torque' or 'velocity'.
        terrain: Terrain preset, 'rigid' or 'soil'.
        seed: Seed of the simulator (noise, grouser phases).
        duration: Simulated time, s, or None for the experiment's default; the
            reference is shortened to end ``settle_time`` before it.
        trajectory_file: A trajectory YAML file (docs/trajectories.md) to track
            instead of the experiment's own reference (relative files start at
            the measured pose), or None.
        config_overrides: Controller parameters (flat dotted names) set on top
            of the experiment's preset, e.g. ``{'wgc.model': 'observer'}``.
        terrain_overrides: Terrain fields changed from the preset, e.g.
            ``{'friction': 0.5}``.
        payload_mass: Mass added to the last arm link (a grasped payload the
            controller does not know), kg.
        noise_scale: Multiplies the simulator's default sensor noise (0: none).
        record_every: Record every n-th control period (5: 200 Hz of the 1 kHz loop; the
            controller and plant always run every period).
        progress: Show the progress display on stderr.
        label: Name of the run in tables and plots ('' for the default).
    """

    platform_mode: str = 'torque'
    terrain: str = 'soil'
    seed: int = 0
    duration: float | None = None
    trajectory_file: Path | None = None
    config_overrides: Mapping = dataclasses.field(default_factory=dict)
    terrain_overrides: Mapping = dataclasses.field(default_factory=dict)
    payload_mass: float = 0.0
    noise_scale: float = 0.0
    record_every: int = 5
    progress: bool = True
    label: str = ''

    def __post_init__(self) -> None:
        """Validate the options.

        Raises:
            ConfigError: On an unknown mode or terrain or a bad number.
        """
        if self.platform_mode not in PLATFORM_MODES:
            raise ConfigError(f'platform_mode: expected one of {PLATFORM_MODES}, got '
                              f'{self.platform_mode!r}')
        if self.terrain not in TERRAINS:
            raise ConfigError(f'terrain: expected one of {TERRAINS}, got {self.terrain!r}')
        if self.duration is not None and not (math.isfinite(self.duration)
                                              and self.duration > 0.0):
            raise ConfigError(f'duration: expected a positive number of seconds, got '
                              f'{self.duration!r}')
        if not (math.isfinite(self.payload_mass) and self.payload_mass >= 0.0):
            raise ConfigError(f'payload_mass: expected >= 0 kg, got {self.payload_mass!r}')
        if not (math.isfinite(self.noise_scale) and self.noise_scale >= 0.0):
            raise ConfigError(f'noise_scale: expected >= 0, got {self.noise_scale!r}')
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or self.seed < 0:
            raise ConfigError(f'seed: expected an integer >= 0, got {self.seed!r}')
        if self.trajectory_file is not None:
            object.__setattr__(self, 'trajectory_file', Path(self.trajectory_file))
        object.__setattr__(self, 'config_overrides', dict(self.config_overrides))
        object.__setattr__(self, 'terrain_overrides', dict(self.terrain_overrides))

    def replace(self, **changes) -> RunOptions:
        """Return a copy with some fields changed (validated)."""
        return dataclasses.replace(self, **changes)

    @property
    def name(self) -> str:
        """The run's label, or '<platform_mode>/<terrain>' by default."""
        return self.label or f'{self.platform_mode}/{self.terrain}'


@dataclasses.dataclass(frozen=True)
class RunResult:
    """What one run gives.

    Attributes:
        experiment: 'exp1', 'exp2' or 'exp3'.
        options: The options of the run.
        log: The recorded time series.
        metrics: Scored on the simulator's ground truth (dict of floats).
        metrics_odometry: The same figures from the controller's odometry-based poses.
        extra: Experiment-specific figures (e.g. Exp. 3 push responses).
        controller_parameters: The controller parameters used (flat dict).
    """

    experiment: str
    options: RunOptions
    log: RunLog
    metrics: dict
    metrics_odometry: dict
    extra: dict
    controller_parameters: dict

    def to_dict(self) -> dict:
        """Return the JSON document of the run (without the time series)."""
        o = self.options
        return {
            'experiment': self.experiment,
            'label': o.name,
            'platform_mode': o.platform_mode,
            'terrain': o.terrain,
            'seed': o.seed,
            'trajectory_file': None if o.trajectory_file is None else str(o.trajectory_file),
            'payload_mass_kg': o.payload_mass,
            'noise_scale': o.noise_scale,
            'terrain_overrides': dict(o.terrain_overrides),
            'config_overrides': dict(o.config_overrides),
            'metrics': self.metrics,
            'metrics_odometry': self.metrics_odometry,
            'extra': self.extra,
            'run': dict(self.log.meta),
            'controller_parameters': self.controller_parameters,
        }


class Experiment(abc.ABC):
    """One of the paper's experiments.

    Subclasses set the class attributes and implement the hooks.

    Attributes:
        name: 'exp1', 'exp2' or 'exp3'.
        title: One-line description.
        config_file: Gain preset in config/ (ROS 2 parameter file, Table 1).
        default_platform_modes: Platform modes run when the user names none.
        default_terrains: Terrains run when the user names none.
        trajectory_start: Time the reference starts, s (the controller holds before).
        settle_time: Time simulated after the reference stops, s.
    """

    name: str = ''
    title: str = ''
    config_file: str = ''
    default_platform_modes: tuple = ('torque',)
    default_terrains: tuple = ('soil',)
    trajectory_start: float = 0.5
    settle_time: float = 5.0

    @abc.abstractmethod
    def default_duration(self) -> float:
        """Return the simulated time of a full run, s."""

    @abc.abstractmethod
    def make_trajectory(
        self, state: RobotState, model, params: dict, options: RunOptions, t_end: float
    ):
        """Return the reference, starting at the measured state at ``trajectory_start``.

        Args:
            state: Measured state after the reset.
            model: The controller's :class:`~rover_wbc.whole_body_model.WholeBodyModel`
                (for the measured end-effector pose).
            params: The controller parameters (flat dict).
            options: The run's options.
            t_end: Latest time the reference may stop, s.
        """

    def disturbances(self, options: RunOptions) -> DisturbanceSchedule:
        """Return the pushes of a run (none by default)."""
        return DisturbanceSchedule()

    @abc.abstractmethod
    def score(self, log: RunLog) -> tuple[dict, dict]:
        """Return ``(metrics from ground truth, metrics from odometry)`` as dicts."""

    def extra_metrics(self, log: RunLog, options: RunOptions) -> dict:
        """Return experiment-specific figures (none by default)."""
        return {}

    @abc.abstractmethod
    def plot(self, results: list[RunResult], out_dir: Path) -> list[Path]:
        """Write the experiment's figures for ``results`` into ``out_dir``; return the paths."""

    def duration_of(self, options: RunOptions) -> float:
        """Return the simulated time of a run with ``options``, s.

        An explicit ``options.duration`` wins; with a trajectory file it is the
        file's end plus :attr:`settle_time`; else :meth:`default_duration`.
        """
        if options.duration is not None:
            return float(options.duration)
        if options.trajectory_file is not None:
            from rover_wbc.experiments.factory import reference_end_time

            return reference_end_time(options.trajectory_file, self.trajectory_start) + (
                self.settle_time
            )
        return self.default_duration()

    def run(self, options: RunOptions, progress_stream=sys.stderr) -> RunResult:
        """Run the experiment once and score it.

        Raises:
            ConfigError: On bad options (e.g. a duration too short for the reference).
        """
        from rover_wbc.experiments.factory import build_controller, build_plant, load_reference
        from rover_wbc.experiments.runner import ClosedLoopRunner, RunSpec

        duration = self.duration_of(options)
        if duration <= self.trajectory_start + 1.0:
            raise ConfigError(f'{self.name}: duration {duration} s is too short (the reference '
                              f'starts at {self.trajectory_start} s)')
        controller, model, params = build_controller(self.config_file, options)
        plant = build_plant(model.description, options)
        t_latest = duration - min(self.settle_time, 0.3 * duration)

        def make_trajectory(state):
            if options.trajectory_file is not None:
                return load_reference(options.trajectory_file, state, model, params,
                                      self.trajectory_start)
            return self.make_trajectory(state, model, params, options, t_latest)

        spec = RunSpec(
            label=f'{self.name} {options.name}',
            make_trajectory=make_trajectory,
            duration=duration,
            trajectory_start=self.trajectory_start,
            disturbances=self.disturbances(options),
            record_every=options.record_every,
        )
        runner = ClosedLoopRunner(controller, plant,
                                  progress_stream if options.progress else None)
        log = runner.run(spec)
        truth, odom = self.score(log)
        return RunResult(
            experiment=self.name,
            options=options,
            log=log,
            metrics=truth,
            metrics_odometry=odom,
            extra=self.extra_metrics(log, options),
            controller_parameters=params,
        )
