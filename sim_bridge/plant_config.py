"""Configuration of the simulated rover: time step, actuator models, noise and start pose.

:class:`PlantConfig` is a frozen dataclass; every field has an SI unit and a
documented default. docs/simulation.md explains the models the numbers
parametrise (steering servo, drive loop, arm safe hold).
"""

from __future__ import annotations

from collections.abc import Mapping
import dataclasses
import math

import numpy as np

from rover_wbc.description.jaco2 import HOME_ARM_Q, READY_ARM_Q
from rover_wbc.exceptions import ConfigError
from rover_wbc.robot_state import PlatformMode
from sim_bridge.terrain import RIGID, Terrain

KINOVA_HOME = HOME_ARM_Q
"""Approximately Kinova's Jaco2 'home' pose (folded, hand in front), rad."""


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f'{name}: expected a finite number, got {value!r}')
    return float(value)


def _positive(name: str, value, allow_zero: bool = False) -> float:
    v = _finite(name, value)
    if v < 0.0 or (v == 0.0 and not allow_zero):
        raise ConfigError(f'{name}: must be {">=" if allow_zero else ">"} 0, got {v}')
    return v


def _tuple(name: str, value, size: int, allow_zero: bool = True, positive: bool = True) -> tuple:
    try:
        items = tuple(value)
    except TypeError:
        raise ConfigError(f'{name}: expected {size} numbers, got {value!r}') from None
    if len(items) != size:
        raise ConfigError(f'{name}: expected {size} numbers, got {len(items)}: {value!r}')
    if positive:
        return tuple(_positive(f'{name}[{i}]', v, allow_zero) for i, v in enumerate(items))
    return tuple(_finite(f'{name}[{i}]', v) for i, v in enumerate(items))


@dataclasses.dataclass(frozen=True)
class PlantConfig:
    """Parameters of :class:`sim_bridge.rover_plant.RoverPlant`.

    Time:
        control_period: Period of one plant step (command hold and state
            sample), s; 1 ms as on the rover's EtherCAT bus.
        substeps: Physics steps per control period (physics time step =
            control_period / substeps; at most 1 ms).

    Steering servo (one per wheel; docs/simulation.md, "Steering servo"):
        steering_bandwidth: −3 dB bandwidth f_s of the servo's second-order
            reference model, Hz (ω_n = 2π f_s; with ζ = 1/√2 the −3 dB
            frequency of the model equals ω_n).
        steering_damping_ratio: Damping ratio ζ of the reference model.
        steering_rate_limit: Steering rate limit, rad/s; None: the robot
            description's limit.
        steering_acceleration_limit: Acceleration limit of the reference
            model, rad/s² (a drive's ramp limit; above the 8 Hz model's
            small-signal accelerations).
        steering_stiffness: Stiffness of the drive's inner position loop
            tracking the reference model, Nm/rad.
        steering_inner_damping_ratio: Damping ratio of the inner loop (its
            damping gain is computed from the steering axis inertia).
        steering_armature: Reflected rotor inertia of the geared steering
            motor, kg·m² (added to the steering joints; a gear ratio N and
            rotor inertia J give N²·J).

    Wheel drives:
        drive_mode: Initial drive mode: torque (motor current loop) or
            velocity (the drive's internal PI rate loop).
        drive_velocity_gain: Proportional gain k_v of the rate loop, Nm·s/rad.
        drive_integral_gain: Integral gain k_i of the rate loop, Nm/rad.

    Arm safe hold (used by the safe stop, e.g. when the watchdog trips):
        arm_hold_stiffness: Joint stiffness holding the pose at the stop,
            Nm/rad, shape (6,); zeros give gravity-compensated damping only.
        arm_hold_damping: Joint damping, Nm·s/rad, shape (6,).
        arm_hold_gravity_compensation: Add the arm's gravity (and Coriolis)
            torques from the simulator's own model during the hold.
        arm_armature: Rotor inertia added to each arm joint, kg·m², shape (6,)
            (zero by default, matching the controller's pinocchio model).

    Sensor model:
        noise_joint_position: Standard deviation of the joint position
            noise, rad (all 14 joints).
        noise_joint_velocity: Standard deviation of the joint velocity noise, rad/s.
        noise_joint_effort: Standard deviation of the joint effort noise, Nm.
        odometry_decimation: Wheel odometry is updated every this many
            control periods (1: every period, as on the rover).
        seed: Seed of the noise generator and of the grouser phases.

    Start:
        settle_time: Time the rover settles on the ground (steering and
            drives holding, arm holding) before t = 0, s.
        initial_arm_q: Arm joint angles at reset, rad, shape (6,).
        initial_base_pose: Platform pose (x, y, θ) in the world (= odom)
            frame at reset, m and rad.
        initial_steering: Steering angles at reset, rad, shape (4,).

    Terrain:
        terrain: The wheel–ground parameters (:class:`sim_bridge.terrain.Terrain`).
    """

    control_period: float = 0.001
    substeps: int = 1
    steering_bandwidth: float = 8.0
    steering_damping_ratio: float = 1.0 / math.sqrt(2.0)
    steering_rate_limit: float | None = None
    steering_acceleration_limit: float = 60.0
    steering_stiffness: float = 5000.0
    steering_inner_damping_ratio: float = 1.0
    steering_armature: float = 0.05
    drive_mode: PlatformMode = PlatformMode.VELOCITY
    drive_velocity_gain: float = 20.0
    drive_integral_gain: float = 200.0
    arm_hold_stiffness: tuple = (100.0, 100.0, 100.0, 20.0, 20.0, 20.0)
    arm_hold_damping: tuple = (10.0, 10.0, 10.0, 1.0, 1.0, 1.0)
    arm_hold_gravity_compensation: bool = True
    arm_armature: tuple = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    noise_joint_position: float = 0.0
    noise_joint_velocity: float = 0.0
    noise_joint_effort: float = 0.0
    odometry_decimation: int = 1
    seed: int = 0
    settle_time: float = 0.5
    initial_arm_q: tuple = READY_ARM_Q
    initial_base_pose: tuple = (0.0, 0.0, 0.0)
    initial_steering: tuple = (0.0, 0.0, 0.0, 0.0)
    terrain: Terrain = RIGID

    def __post_init__(self) -> None:
        """Validate every field and normalise sequences to tuples of floats.

        Raises:
            ConfigError: On a value of the wrong type, shape or range.
        """
        set_ = object.__setattr__
        set_(self, 'control_period', _positive('control_period', self.control_period))
        for name in ('substeps', 'odometry_decimation', 'seed'):
            value = getattr(self, name)
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            if isinstance(value, bool) or not isinstance(value, int | np.integer):
                raise ConfigError(f'{name}: expected an integer, got {value!r}')
            lower = 0 if name == 'seed' else 1
            if value < lower:
                raise ConfigError(f'{name}: must be >= {lower}, got {value}')
            set_(self, name, int(value))
        if self.control_period / self.substeps > 0.001 + 1e-12:
            raise ConfigError(
                f'physics time step control_period/substeps = '
                f'{self.control_period / self.substeps} s exceeds 1 ms; raise substeps'
            )
        for name in (
            'steering_bandwidth',
            'steering_damping_ratio',
            'steering_stiffness',
            'steering_inner_damping_ratio',
            'steering_acceleration_limit',
            'drive_velocity_gain',
        ):
            set_(self, name, _positive(name, getattr(self, name)))
        if self.steering_rate_limit is not None:
            set_(
                self,
                'steering_rate_limit',
                _positive('steering_rate_limit', self.steering_rate_limit),
            )
        for name in (
            'drive_integral_gain',
            'noise_joint_position',
            'noise_joint_velocity',
            'noise_joint_effort',
            'settle_time',
        ):
            set_(self, name, _positive(name, getattr(self, name), allow_zero=True))
        set_(
            self,
            'steering_armature',
            _positive('steering_armature', self.steering_armature, allow_zero=True),
        )
        try:
            set_(self, 'drive_mode', PlatformMode(self.drive_mode))
        except ValueError:
            raise ConfigError(
                f'drive_mode: expected one of {[m.value for m in PlatformMode]}, '
                f'got {self.drive_mode!r}'
            ) from None
        set_(self, 'arm_hold_stiffness', _tuple('arm_hold_stiffness', self.arm_hold_stiffness, 6))
        set_(self, 'arm_hold_damping', _tuple('arm_hold_damping', self.arm_hold_damping, 6))
        set_(self, 'arm_armature', _tuple('arm_armature', self.arm_armature, 6))
        set_(self, 'arm_hold_gravity_compensation', bool(self.arm_hold_gravity_compensation))
        set_(
            self,
            'initial_arm_q',
            _tuple('initial_arm_q', self.initial_arm_q, 6, positive=False),
        )
        set_(
            self,
            'initial_base_pose',
            _tuple('initial_base_pose', self.initial_base_pose, 3, positive=False),
        )
        set_(
            self,
            'initial_steering',
            _tuple('initial_steering', self.initial_steering, 4, positive=False),
        )
        if not isinstance(self.terrain, Terrain):
            raise ConfigError(f'terrain: expected a Terrain, got {type(self.terrain).__name__}')

    @property
    def physics_timestep(self) -> float:
        """Physics time step control_period / substeps, s."""
        return self.control_period / self.substeps

    def replace(self, **changes) -> PlantConfig:
        """Return a validated copy with some fields changed.

        Raises:
            ConfigError: On an unknown field or an invalid value.
        """
        known = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise ConfigError(f'plant config: unknown fields {unknown}')
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_dict(cls, data: Mapping) -> PlantConfig:
        """Build a configuration from a mapping; ``terrain`` may be a name or a mapping.

        Raises:
            ConfigError: On an unknown key or an invalid value.
        """
        if not isinstance(data, Mapping):
            raise ConfigError(f'plant config: expected a mapping, got {type(data).__name__}')
        data = dict(data)
        terrain = data.get('terrain')
        if isinstance(terrain, str):
            data['terrain'] = Terrain.from_dict({'name': terrain})
        elif isinstance(terrain, Mapping):
            data['terrain'] = Terrain.from_dict(terrain)
        return cls().replace(**data)
