"""Controller configuration: gains, limits and modes, with a flat ROS-style parameter schema.

:class:`ControllerConfig` is a frozen value holding everything the whole-body
controller is tuned with (Table 1 of the paper for the gains). :data:`PARAMETERS`
lists every tunable as a :class:`ParameterSpec` with a flat dotted name
(``task.omega_x``, ``limits.v_ref_max``...), unit, range and whether a runtime
change is unsafe (``read_only``). The ROS node declares exactly these
parameters; the preset files ``config/exp1.yaml`` ... ``config/hardware.yaml``
are ROS 2 parameter files whose controller keys are these names.

Conversions: :meth:`ControllerConfig.from_parameters` (flat mapping to config,
:class:`~rover_wbc.exceptions.ConfigError` with a reason on any bad value),
:meth:`ControllerConfig.to_parameters` (config to flat dict),
:meth:`ControllerConfig.with_parameters` (apply a partial update, as
``ros2 param set`` does) and :func:`load_parameter_file`.
"""

from __future__ import annotations

from collections.abc import Mapping
import dataclasses
import math
from pathlib import Path

from rover_wbc.exceptions import ConfigError
from rover_wbc.robot_state import ControlMode, PlatformMode

CONTROL_MODES = ('task', 'joint')
PLATFORM_MODES = ('torque', 'velocity')
REGULATION_VARIANTS = ('kinematic', 'impedance')
DAMPING_METHODS = ('scalar', 'double_diagonalization')
WGC_MODELS = ('none', 'rolling_resistance', 'observer')


@dataclasses.dataclass(frozen=True)
class ParameterSpec:
    """One controller parameter as the ROS node declares it.

    Attributes:
        name: Flat dotted name, e.g. ``'task.omega_x'``.
        default: Default value: float, int, str, or a tuple of floats/ints
            (a fixed-length array).
        unit: SI unit (``'1/s'``, ``'N/m'``...), ``''`` for dimensionless.
        description: One-line description for the parameter descriptor.
        min: Inclusive lower bound (per element for arrays), or None.
        max: Inclusive upper bound (per element for arrays), or None.
        read_only: True where a change at run time is unsafe (set at start-up only).
        choices: Allowed values of a string parameter (empty: any).
    """

    name: str
    default: object
    unit: str
    description: str
    min: float | None = None
    max: float | None = None
    read_only: bool = False
    choices: tuple = ()

    @property
    def kind(self) -> str:
        """One of ``'float'``, ``'int'``, ``'str'``, ``'float_array'``, ``'int_array'``."""
        d = self.default
        if isinstance(d, str):
            return 'str'
        if isinstance(d, bool):
            return 'bool'
        if isinstance(d, int):
            return 'int'
        if isinstance(d, float):
            return 'float'
        if all(isinstance(x, int) and not isinstance(x, bool) for x in d):
            return 'int_array'
        return 'float_array'

    @property
    def length(self) -> int | None:
        """Required array length, or None for scalars and strings."""
        return len(self.default) if self.kind.endswith('_array') else None

    def coerce(self, value) -> object:
        """Return ``value`` converted to this parameter's type, or raise.

        Raises:
            ConfigError: Wrong type, wrong length, non-finite, out of range or
                not one of the choices; the message names the parameter.
        """
        kind = self.kind
        if kind == 'str':
            if not isinstance(value, str):
                raise ConfigError(f'{self.name}: expected a string, got {value!r}')
            if self.choices and value not in self.choices:
                raise ConfigError(f'{self.name}: {value!r} is not one of {self.choices}')
            return value
        if kind.endswith('_array'):
            if isinstance(value, str | bytes) or not hasattr(value, '__len__'):
                raise ConfigError(
                    f'{self.name}: expected a list of {self.length} numbers, got {value!r}'
                )
            items = list(value)
            if len(items) != self.length:
                raise ConfigError(
                    f'{self.name}: expected {self.length} values, got {len(items)}'
                )
            scalar = 'int' if kind == 'int_array' else 'float'
            return tuple(self._scalar(x, scalar, f'{self.name}[{i}]') for i, x in enumerate(items))
        return self._scalar(value, kind, self.name)

    def _scalar(self, x, kind: str, label: str):
        if isinstance(x, bool) or not isinstance(x, int | float):
            raise ConfigError(f'{label}: expected a number, got {x!r}')
        if kind == 'int':
            if isinstance(x, float) and not x.is_integer():
                raise ConfigError(f'{label}: expected an integer, got {x!r}')
            x = int(x)
        else:
            x = float(x)
            if not math.isfinite(x):
                raise ConfigError(f'{label}: must be finite, got {x!r}')
        if self.min is not None and x < self.min:
            raise ConfigError(f'{label}: {x!r} is below the minimum {self.min} {self.unit}')
        if self.max is not None and x > self.max:
            raise ConfigError(f'{label}: {x!r} is above the maximum {self.max} {self.unit}')
        return x


_POS = 1e-9  # lower bound of gains that must be positive definite

PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec('control_mode', 'task', '', 'Tracking law: task (eq. 37, 47) or joint (eq. 10)',
                  read_only=True, choices=CONTROL_MODES),
    ParameterSpec('platform_mode', 'torque', '',
                  'Drive interface: torque (eq. 10/37) or velocity (eq. 27-35); '
                  'switched at run time only when safe', choices=PLATFORM_MODES),
    # Joint space (eq. 10-11), coordinates q = (x, y, theta, eta1..eta6).
    ParameterSpec('joint.omega', (0.1, 0.1, 0.1, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0), '1/s',
                  'Omega of eq. 11 (x, y, theta, arm joints 1-6)', _POS, 100.0),
    ParameterSpec('joint.k', (1500.0, 1500.0, 150.0, 40.0, 40.0, 40.0, 8.0, 8.0, 8.0),
                  'N/m, Nm/rad', 'Stiffness K of eq. 10 (x, y, theta, arm joints 1-6)',
                  _POS, 1e5),
    ParameterSpec('joint.zeta', 0.5, '', 'Damping ratio of the joint-space damping H', 0.0, 5.0),
    # Task space (eq. 37-53).
    ParameterSpec('task.omega_x', (0.7, 0.5, 0.5, 0.1, 0.1, 0.1), '1/s',
                  'Omega_x of eq. 40 (x, y, z, rotation x, y, z; odom axes)', _POS, 100.0),
    ParameterSpec('task.k_trans', (750.0, 750.0, 750.0), 'N/m',
                  'Translational stiffness K_trans of eq. 37', _POS, 1e5),
    ParameterSpec('task.k_rot', (75.0, 75.0, 75.0), 'Nm/rad',
                  'Rotational stiffness K_rot of eq. 37', _POS, 1e4),
    ParameterSpec('task.zeta', (0.7, 0.7, 0.7, 0.7, 0.7, 0.7), '',
                  'Damping ratios of the six task directions', 0.0, 5.0),
    ParameterSpec('task.l_ns', (0.1, 0.1, 0.1), '1/s',
                  'L of eq. 53 (null-space joints, in the order of task.null_space_joints)',
                  _POS, 100.0),
    ParameterSpec('task.g_ns', (50.0, 50.0, 50.0), 'Nm/rad', 'G of eq. 48 (null-space stiffness)',
                  _POS, 1e4),
    ParameterSpec('task.zeta_ns', 0.7, '', 'Damping ratio of the null-space joints', 0.0, 5.0),
    ParameterSpec('task.null_space_joints', (4, 5, 6), '',
                  'Arm joints (1-6) used as null-space coordinates q_y (eq. 45)', 1, 6,
                  read_only=True),
    # End of trajectory (Section III.C).
    ParameterSpec('regulation.variant', 'kinematic', '',
                  'Regulation law after the reference stops: kinematic (locked phi, JSv = '
                  '-Omega_x x~) or impedance (v_ref = 0)', choices=REGULATION_VARIANTS),
    ParameterSpec('regulation.null_space_joint', 6, '',
                  'The one arm joint kept as null space in regulation (one of '
                  'task.null_space_joints; its L, G entries are used)', 1, 6, read_only=True),
    # Damping H.
    ParameterSpec('damping.method', 'double_diagonalization', '',
                  'scalar (H = 2 zeta sqrt(S^T K m), Exp. 1) or double_diagonalization '
                  '(ref. [40])',
                  choices=DAMPING_METHODS),
    ParameterSpec('damping.mass', 42.0, 'kg', 'Platform mass m of the scalar damping rule',
                  _POS, 1e4),
    ParameterSpec('damping.update_period', 1, 'cycles',
                  'Recompute the double-diagonalization damping every N cycles', 1, 1000),
    ParameterSpec('damping.floor_platform', 1.0, 'Ns/m',
                  'Damping added on v so that H stays positive definite', 0.0, 1e4),
    ParameterSpec('damping.floor_arm', 0.01, 'Nms/rad',
                  'Damping added on each arm joint so that H stays positive definite', 0.0, 100.0),
    # Limits.
    ParameterSpec('limits.v_ref_max', 0.5, 'm/s', 'Bound on |v_ref|', 1e-3, 5.0),
    ParameterSpec('limits.v_eps', 0.01, 'm/s',
                  'Below this |w_xy| the steering direction is held (v -> 0 policy)', 1e-5, 0.5),
    ParameterSpec('limits.kappa_max', 1.5, '1/m', 'Bound on |kappa_ref|', 1e-3, 100.0),
    ParameterSpec('limits.beta_rate_max', 1.0, 'rad/s', 'Bound on |d beta_ref / dt|', 1e-3, 100.0),
    ParameterSpec('limits.kappa_rate_max', 2.0, '1/(m s)', 'Bound on |d kappa_ref / dt|',
                  1e-3, 1000.0),
    ParameterSpec('limits.steering_rate_max', 1.5, 'rad/s',
                  'Bound on each steering rate feed-forward (also capped by the description)',
                  1e-3, 100.0),
    ParameterSpec('limits.arm_torque_max', (30.5, 30.5, 30.5, 6.8, 6.8, 6.8), 'Nm',
                  'Per-joint arm torque saturation (Jaco2 peak torques)', 0.0, 1000.0),
    ParameterSpec('limits.drive_torque_max', 20.0, 'Nm',
                  'Drive torque saturation per wheel (also capped by the description)',
                  0.0, 1000.0),
    ParameterSpec('limits.wheel_rate_max', 8.0, 'rad/s',
                  'Wheel rate saturation (also capped by the description)', 0.0, 1000.0),
    ParameterSpec('limits.mode_switch_v_max', 0.05, 'm/s',
                  'Platform mode switches are refused above this |v| or |v_ref|', 0.0, 5.0),
    ParameterSpec('limits.dt_max', 0.02, 's',
                  'Longest time step used by the rate limiters (stale cycles)', 1e-4, 1.0),
    # Wheel-ground compensation tau_wgc (eq. 6-7).
    ParameterSpec('wgc.model', 'none', '',
                  'tau_wgc model: none, rolling_resistance or observer (momentum observer)',
                  choices=WGC_MODELS),
    ParameterSpec('wgc.c_rr', 0.05, '', 'Rolling-resistance coefficient', 0.0, 2.0),
    ParameterSpec('wgc.v_smooth', 0.02, 'm/s', 'Velocity scale of the smoothed sign(v)',
                  1e-4, 1.0),
    ParameterSpec('wgc.observer_gain', 5.0, '1/s', 'Momentum-observer gain (bandwidth)',
                  0.0, 1000.0),
    ParameterSpec('wgc.observer_limit', 150.0, 'N', 'Bound on the observed platform force',
                  0.0, 1e4),
)
"""Every controller parameter, in declaration order."""

PARAMETERS_BY_NAME: dict[str, ParameterSpec] = {p.name: p for p in PARAMETERS}


@dataclasses.dataclass(frozen=True)
class JointGains:
    """Joint-space gains (eq. 10-11). Arrays over q = (x, y, θ, η1..η6).

    Attributes:
        omega: Ω (9,), 1/s.
        k: K (9,), N/m for x, y, Nm/rad for θ and the arm joints.
        zeta: Damping ratio of H (scalar).
    """

    omega: tuple
    k: tuple
    zeta: float


@dataclasses.dataclass(frozen=True)
class TaskGains:
    """Task-space gains (eq. 37-53).

    Attributes:
        omega_x: Ω_x (6,), 1/s (x, y, z, rotation x, y, z in odom axes).
        k_trans: K_trans (3,), N/m.
        k_rot: K_rot (3,), Nm/rad.
        zeta: Damping ratios (6,) of the task directions.
        l_ns: L (3,), 1/s, of eq. 53.
        g_ns: G (3,), Nm/rad, of eq. 48.
        zeta_ns: Damping ratio of the null-space joints.
        null_space_joints: Arm joint numbers (1-6) forming q_y, default (4, 5, 6).
    """

    omega_x: tuple
    k_trans: tuple
    k_rot: tuple
    zeta: tuple
    l_ns: tuple
    g_ns: tuple
    zeta_ns: float
    null_space_joints: tuple


@dataclasses.dataclass(frozen=True)
class RegulationConfig:
    """End-of-trajectory regulation (Section III.C).

    Attributes:
        variant: ``'kinematic'`` or ``'impedance'``.
        null_space_joint: The arm joint (1-6) kept as null space.
    """

    variant: str
    null_space_joint: int


@dataclasses.dataclass(frozen=True)
class DampingConfig:
    """How the damping matrix H is formed.

    Attributes:
        method: ``'scalar'`` or ``'double_diagonalization'``.
        mass: Platform mass m of the scalar rule, kg.
        update_period: Recompute the double-diagonalization H every N cycles.
        floor_platform: Damping added on v, Ns/m.
        floor_arm: Damping added on each arm joint, Nms/rad.
    """

    method: str
    mass: float
    update_period: int
    floor_platform: float
    floor_arm: float


@dataclasses.dataclass(frozen=True)
class Limits:
    """Limits enforced by the controller (SI units).

    Attributes:
        v_ref_max: |v_ref| bound, m/s.
        v_eps: Translational speed below which the steering direction is held, m/s.
        kappa_max: |κ_ref| bound, 1/m.
        beta_rate_max: |β̇_ref| bound, rad/s.
        kappa_rate_max: |κ̇_ref| bound, 1/(m s).
        steering_rate_max: Steering-rate feed-forward bound, rad/s.
        arm_torque_max: Arm torque saturation (6,), Nm.
        drive_torque_max: Drive torque saturation, Nm.
        wheel_rate_max: Wheel rate saturation, rad/s.
        mode_switch_v_max: Speed above which a platform mode switch is refused, m/s.
        dt_max: Longest time step the rate limiters use, s.
    """

    v_ref_max: float
    v_eps: float
    kappa_max: float
    beta_rate_max: float
    kappa_rate_max: float
    steering_rate_max: float
    arm_torque_max: tuple
    drive_torque_max: float
    wheel_rate_max: float
    mode_switch_v_max: float
    dt_max: float


@dataclasses.dataclass(frozen=True)
class WheelGroundConfig:
    """The τ_wgc model (eq. 6-7).

    Attributes:
        model: ``'none'``, ``'rolling_resistance'`` or ``'observer'``.
        c_rr: Rolling-resistance coefficient (dimensionless).
        v_smooth: Velocity scale of the smoothed sign, m/s.
        observer_gain: Momentum-observer gain, 1/s.
        observer_limit: Bound on the observed platform force, N.
    """

    model: str
    c_rr: float
    v_smooth: float
    observer_gain: float
    observer_limit: float


_SECTIONS = {
    'joint': JointGains,
    'task': TaskGains,
    'regulation': RegulationConfig,
    'damping': DampingConfig,
    'limits': Limits,
    'wgc': WheelGroundConfig,
}


@dataclasses.dataclass(frozen=True)
class ControllerConfig:
    """Complete, validated configuration of the whole-body controller.

    Build it with :meth:`default`, :meth:`from_parameters` or
    :meth:`from_file`; every field is checked there, so a ``ControllerConfig``
    in hand is always consistent.

    Attributes:
        control_mode: :class:`~rover_wbc.robot_state.ControlMode`.
        platform_mode: :class:`~rover_wbc.robot_state.PlatformMode`.
        joint: Joint-space gains.
        task: Task-space gains.
        regulation: End-of-trajectory regulation.
        damping: Damping matrix H.
        limits: Limits.
        wgc: Wheel-ground compensation model.
    """

    control_mode: ControlMode
    platform_mode: PlatformMode
    joint: JointGains
    task: TaskGains
    regulation: RegulationConfig
    damping: DampingConfig
    limits: Limits
    wgc: WheelGroundConfig

    @classmethod
    def default(cls) -> ControllerConfig:
        """Return the configuration with every parameter at its default (Exp. 2 gains)."""
        return cls.from_parameters({})

    @classmethod
    def from_parameters(cls, mapping: Mapping, strict: bool = True) -> ControllerConfig:
        """Build a configuration from flat dotted parameter names.

        Args:
            mapping: ``{'task.omega_x': [...], 'platform_mode': 'velocity', ...}``;
                missing names take their defaults.
            strict: If True, a name that is not in :data:`PARAMETERS` is an
                error; if False it is ignored (e.g. node-only keys of sim.yaml).

        Raises:
            ConfigError: Unknown name (strict), bad type, length, range, choice,
                or inconsistent values; the message says which and why.
        """
        if not isinstance(mapping, Mapping):
            raise ConfigError(f'parameters: expected a mapping, got {type(mapping).__name__}')
        values = {p.name: p.default for p in PARAMETERS}
        for name, value in mapping.items():
            spec = PARAMETERS_BY_NAME.get(name)
            if spec is None:
                if strict:
                    raise ConfigError(f'{name}: unknown controller parameter')
                continue
            values[name] = spec.coerce(value)
        return cls._from_values(values)

    @classmethod
    def from_file(
        cls, path, node_name: str = 'wbc_node', strict: bool = False
    ) -> ControllerConfig:
        """Load a ROS 2 parameter file (see :func:`load_parameter_file`).

        Node-only keys (rates, topics) are ignored unless ``strict``.
        """
        return cls.from_parameters(load_parameter_file(path, node_name), strict=strict)

    @classmethod
    def _from_values(cls, values: dict) -> ControllerConfig:
        sections = {}
        for section, klass in _SECTIONS.items():
            kwargs = {
                f.name: values[f'{section}.{f.name}'] for f in dataclasses.fields(klass)
            }
            sections[section] = klass(**kwargs)
        cfg = cls(
            control_mode=ControlMode(values['control_mode']),
            platform_mode=PlatformMode(values['platform_mode']),
            **sections,
        )
        cfg._validate()
        return cfg

    def _validate(self) -> None:
        ns = self.task.null_space_joints
        if len(set(ns)) != len(ns):
            raise ConfigError(f'task.null_space_joints: joints must be distinct, got {ns}')
        if self.regulation.null_space_joint not in ns:
            raise ConfigError(
                f'regulation.null_space_joint: {self.regulation.null_space_joint} must be one '
                f'of task.null_space_joints {ns} (its L and G entries are used)'
            )
        if self.limits.v_eps >= self.limits.v_ref_max:
            raise ConfigError(
                f'limits.v_eps: {self.limits.v_eps} m/s must be below limits.v_ref_max '
                f'{self.limits.v_ref_max} m/s'
            )

    def to_parameters(self) -> dict:
        """Return the flat ``{name: value}`` dict (lists for arrays) of every parameter."""
        out = {
            'control_mode': self.control_mode.value,
            'platform_mode': self.platform_mode.value,
        }
        for section in _SECTIONS:
            obj = getattr(self, section)
            for f in dataclasses.fields(obj):
                value = getattr(obj, f.name)
                out[f'{section}.{f.name}'] = list(value) if isinstance(value, tuple) else value
        return out

    def with_parameters(self, mapping: Mapping) -> ControllerConfig:
        """Return a copy with the given flat parameters changed (all at once, validated).

        Raises:
            ConfigError: As :meth:`from_parameters` (strict); ``self`` is unchanged.
        """
        merged = self.to_parameters()
        for name in mapping:
            if name not in PARAMETERS_BY_NAME:
                raise ConfigError(f'{name}: unknown controller parameter')
        merged.update(mapping)
        return ControllerConfig.from_parameters(merged)

    def read_only_changes(self, other: ControllerConfig) -> tuple[str, ...]:
        """Names of read-only parameters whose values differ between ``self`` and ``other``."""
        a, b = self.to_parameters(), other.to_parameters()
        return tuple(p.name for p in PARAMETERS if p.read_only and a[p.name] != b[p.name])


def _flatten(prefix: str, data: Mapping, out: dict) -> None:
    for key, value in data.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            _flatten(f'{name}.', value, out)
        else:
            out[name] = value


def load_parameter_file(path, node_name: str = 'wbc_node') -> dict:
    """Read the parameters of ``node_name`` from a ROS 2 parameter YAML file.

    The file has the form ``{node_name: {ros__parameters: {...}}}`` (a
    ``/**`` wildcard entry is merged first). Nested mappings are flattened to
    dotted names, as ROS 2 does: ``task: {omega_x: [...]}`` gives
    ``'task.omega_x'``.

    Returns:
        The flat ``{name: value}`` dict (not validated; pass it to
        :meth:`ControllerConfig.from_parameters`).

    Raises:
        ConfigError: If the file cannot be read, is not YAML, or has no
            ``ros__parameters`` for ``node_name``.
    """
    import yaml

    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text(encoding='utf-8'))
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f'{path}: cannot read parameter file: {exc}') from exc
    if not isinstance(doc, Mapping):
        raise ConfigError(f'{path}: expected a mapping at the top level')
    out: dict = {}
    found = False
    for key in ('/**', node_name, f'/{node_name}'):
        entry = doc.get(key)
        if entry is None:
            continue
        params = entry.get('ros__parameters') if isinstance(entry, Mapping) else None
        if not isinstance(params, Mapping):
            raise ConfigError(f'{path}: {key}: expected a ros__parameters mapping')
        _flatten('', params, out)
        found = True
    if not found:
        raise ConfigError(f'{path}: no ros__parameters for node {node_name!r}')
    return out


__all__ = [
    'CONTROL_MODES',
    'ControllerConfig',
    'DAMPING_METHODS',
    'DampingConfig',
    'JointGains',
    'Limits',
    'PARAMETERS',
    'PARAMETERS_BY_NAME',
    'PLATFORM_MODES',
    'ParameterSpec',
    'REGULATION_VARIANTS',
    'RegulationConfig',
    'TaskGains',
    'WGC_MODELS',
    'WheelGroundConfig',
    'load_parameter_file',
]
