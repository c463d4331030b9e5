"""Geometry and mass parameters of the rover platform and its wheel modules.

The real LRU2 rover's dimensions are not public. The defaults below are
plausible LRU2-like values chosen for this project (a 42 kg chassis, four
independently steered and driven wheels at (±0.35, ±0.30) m); they are *not*
the real rover's numbers. ``config/robot_description.yaml`` holds the same
defaults; docs/robot_description.md explains every parameter.
"""

from __future__ import annotations

from collections.abc import Mapping
import dataclasses
import math
from pathlib import Path

from rover_wbc.exceptions import ConfigError
from rover_wbc.names import WHEELS

_DEFAULT_WHEEL_POSITIONS = ((0.35, 0.30), (0.35, -0.30), (-0.35, 0.30), (-0.35, -0.30))


def box_inertia(mass: float, size: tuple) -> tuple:
    """Principal moments (Ixx, Iyy, Izz), kg·m², of a solid box of ``size`` (x, y, z), m."""
    sx, sy, sz = size
    return (
        mass * (sy * sy + sz * sz) / 12.0,
        mass * (sx * sx + sz * sz) / 12.0,
        mass * (sx * sx + sy * sy) / 12.0,
    )


def _is_number(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _finite_number(name: str, x) -> float:
    if not _is_number(x) or not math.isfinite(x):
        raise ConfigError(f'{name}: expected a finite number, got {x!r}')
    return float(x)


def _number_tuple(name: str, x, size: int) -> tuple:
    if isinstance(x, str | bytes) or not hasattr(x, '__len__') or len(x) != size:
        raise ConfigError(f'{name}: expected a sequence of {size} numbers, got {x!r}')
    return tuple(_finite_number(f'{name}[{i}]', v) for i, v in enumerate(x))


@dataclasses.dataclass(frozen=True)
class RoverGeometry:
    """Rover platform, wheel module and arm mounting parameters (SI units, rad).

    Frames: ``base_link`` is the platform reference frame (x forward, y left,
    z up); its origin is the platform reference point, the centre of the
    chassis box and the point whose planar pose (x, y, θ) the controller uses.

    Attributes:
        platform_mass: Chassis mass, kg (without wheel modules and arm).
        platform_size: Chassis box size (x, y, z), m, centred on ``base_link``.
        platform_inertia: Principal moments of inertia (Ixx, Iyy, Izz) of the
            chassis about its centre, kg·m², axes of ``base_link``. ``None``
            (the default) means: the solid box of ``platform_size``.
        wheel_positions: Steering-axis positions (l_x,i, l_y,i) in
            ``base_link``, m, one pair per wheel in the order fl, fr, rl, rr.
        wheel_radius: Wheel radius r, m.
        wheel_width: Wheel width, m.
        wheel_module_mass: Mass of one wheel module (steering unit plus
            wheel), kg; half is given to the steering link, half to the wheel.
        wheel_axle_height: Height of the wheel axle below the ``base_link``
            origin, m (positive: the axle is lower than the platform frame).
        steering_range: Steering angle range [min, max], rad; at least π wide
            so that the ±π wheel flip can keep every direction reachable, and
            containing 0 (straight ahead).
        steering_rate_limit: Maximum steering rate, rad/s.
        steering_torque_limit: Steering actuator torque limit, Nm.
        drive_torque_limit: Wheel drive torque limit, Nm.
        wheel_rate_limit: Maximum wheel angular rate, rad/s.
        arm_mount_xyz: Position of the arm base frame in ``base_link``, m.
        arm_mount_rpy: Orientation (roll, pitch, yaw; fixed-axis XYZ, as in
            URDF) of the arm base frame in ``base_link``, rad.
    """

    platform_mass: float = 42.0
    platform_size: tuple = (0.60, 0.40, 0.15)
    platform_inertia: tuple | None = None
    wheel_positions: tuple = _DEFAULT_WHEEL_POSITIONS
    wheel_radius: float = 0.10
    wheel_width: float = 0.08
    wheel_module_mass: float = 2.0
    wheel_axle_height: float = 0.25
    steering_range: tuple = (-1.75, 1.75)
    steering_rate_limit: float = 1.5
    steering_torque_limit: float = 30.0
    drive_torque_limit: float = 20.0
    wheel_rate_limit: float = 8.0
    arm_mount_xyz: tuple = (0.20, 0.0, 0.075)
    arm_mount_rpy: tuple = (0.0, 0.785398, 0.0)

    def __post_init__(self) -> None:
        """Normalise sequences to tuples of floats and validate every field.

        Raises:
            ConfigError: If a value is missing, not finite, of the wrong length
                or physically invalid.
        """
        set_ = object.__setattr__
        for name in (
            'platform_mass',
            'wheel_radius',
            'wheel_width',
            'wheel_module_mass',
            'wheel_axle_height',
            'steering_rate_limit',
            'steering_torque_limit',
            'drive_torque_limit',
            'wheel_rate_limit',
        ):
            value = _finite_number(name, getattr(self, name))
            if value <= 0.0:
                raise ConfigError(f'{name}: must be > 0, got {value}')
            set_(self, name, value)
        size = _number_tuple('platform_size', self.platform_size, 3)
        if min(size) <= 0.0:
            raise ConfigError(f'platform_size: every edge must be > 0 m, got {size}')
        set_(self, 'platform_size', size)
        if self.platform_inertia is None:
            inertia = box_inertia(self.platform_mass, size)
        else:
            inertia = _number_tuple('platform_inertia', self.platform_inertia, 3)
        _check_principal_inertia('platform_inertia', inertia)
        set_(self, 'platform_inertia', inertia)

        positions = self.wheel_positions
        if isinstance(positions, Mapping):
            missing = set(WHEELS) - set(positions)
            extra = set(positions) - set(WHEELS)
            if missing or extra:
                raise ConfigError(
                    f'wheel_positions: need exactly the wheels {WHEELS}, '
                    f'missing {sorted(missing)}, unknown {sorted(extra)}'
                )
            positions = tuple(positions[w] for w in WHEELS)
        if isinstance(positions, str) or not hasattr(positions, '__len__') or len(
            positions
        ) != len(WHEELS):
            raise ConfigError(
                f'wheel_positions: expected {len(WHEELS)} (l_x, l_y) pairs in the order '
                f'{WHEELS}, got {positions!r}'
            )
        positions = tuple(
            _number_tuple(f'wheel_positions[{w}]', p, 2)
            for w, p in zip(WHEELS, positions, strict=True)
        )
        for i in range(len(WHEELS)):
            for j in range(i + 1, len(WHEELS)):
                if math.dist(positions[i], positions[j]) < self.wheel_width:
                    raise ConfigError(
                        f'wheel_positions: wheels {WHEELS[i]} and {WHEELS[j]} are closer than '
                        f'the wheel width ({positions[i]} vs {positions[j]})'
                    )
        set_(self, 'wheel_positions', positions)

        lo, hi = _number_tuple('steering_range', self.steering_range, 2)
        if not lo <= 0.0 <= hi:
            raise ConfigError(f'steering_range: must contain 0 rad, got [{lo}, {hi}]')
        if hi - lo < math.pi:
            raise ConfigError(
                f'steering_range: must be at least pi wide so that the ±pi wheel flip keeps '
                f'every direction reachable, got [{lo}, {hi}] ({hi - lo:.4f} rad)'
            )
        if hi - lo >= 2.0 * math.pi:
            raise ConfigError(
                f'steering_range: must be narrower than 2 pi (a steering angle is an '
                f'angle, not a multi-turn position), got [{lo}, {hi}]'
            )
        set_(self, 'steering_range', (lo, hi))
        set_(self, 'arm_mount_xyz', _number_tuple('arm_mount_xyz', self.arm_mount_xyz, 3))
        set_(self, 'arm_mount_rpy', _number_tuple('arm_mount_rpy', self.arm_mount_rpy, 3))

    @property
    def wheel_mass(self) -> float:
        """Mass of one wheel (the rolling part), kg: half the module mass."""
        return 0.5 * self.wheel_module_mass

    @property
    def steering_link_mass(self) -> float:
        """Mass of one steering link (fork, motors), kg: half the module mass."""
        return 0.5 * self.wheel_module_mass

    @property
    def steering_min(self) -> float:
        """Lower steering limit, rad."""
        return self.steering_range[0]

    @property
    def steering_max(self) -> float:
        """Upper steering limit, rad."""
        return self.steering_range[1]

    @classmethod
    def from_dict(cls, data: Mapping) -> RoverGeometry:
        """Build a geometry from a mapping of field names to values.

        Missing keys take their defaults; ``wheel_positions`` may be a list of
        four pairs (order fl, fr, rl, rr) or a mapping from wheel name to pair.

        Raises:
            ConfigError: If ``data`` is not a mapping, holds an unknown key or
                an invalid value.
        """
        if not isinstance(data, Mapping):
            raise ConfigError(f'robot description: expected a mapping, got {type(data).__name__}')
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(
                f'robot description: unknown keys {unknown}; known keys are {sorted(known)}'
            )
        return cls(**dict(data))

    @classmethod
    def from_yaml(cls, path) -> RoverGeometry:
        """Load a geometry from a YAML file holding one mapping (see from_dict).

        Raises:
            ConfigError: If the file cannot be read or parsed, or a value is invalid.
        """
        import yaml

        path = Path(path)
        try:
            text = path.read_text(encoding='utf-8')
        except OSError as exc:
            raise ConfigError(f'{path}: cannot read robot description: {exc}') from exc
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise ConfigError(f'{path}: invalid YAML: {exc}') from exc
        if data is None:
            data = {}
        try:
            return cls.from_dict(data)
        except ConfigError as exc:
            raise ConfigError(f'{path}: {exc}') from exc

    def to_dict(self) -> dict:
        """Return the fields as plain Python values (lists), for YAML or JSON."""
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == 'wheel_positions':
                v = {w: list(p) for w, p in zip(WHEELS, v, strict=True)}
            elif isinstance(v, tuple):
                v = list(v)
            out[f.name] = v
        return out


def _check_principal_inertia(name: str, inertia: tuple) -> None:
    a, b, c = inertia
    if min(inertia) <= 0.0:
        raise ConfigError(f'{name}: principal moments must be > 0 kg m^2, got {inertia}')
    # Physical inertia: each principal moment at most the sum of the other two.
    tol = 1e-12 * (a + b + c)
    if a > b + c + tol or b > a + c + tol or c > a + b + tol:
        raise ConfigError(
            f'{name}: principal moments {inertia} violate the triangle inequality '
            f'(each must be <= the sum of the other two)'
        )
