"""Terrain presets of the simulator: ground friction, rolling resistance and grousers.

A :class:`Terrain` is a frozen set of wheel–ground parameters. Two presets
are provided (:data:`TERRAINS`):

* ``rigid``: a hard floor with high friction and no rolling resistance, the
  setting in which the paper's rolling-without-slipping model (eq. 2) holds
  best.
* ``soil``: loose volcanic-soil-like ground with lower friction, a softer
  contact (visible sinkage), rolling resistance and a grouser ripple (the
  paper's Exp. 1 saw the wheel odometry oscillate at about 1 Hz, which the
  authors attribute to the grousers).

Model of each effect (all applied per wheel i, every physics step):

* Sliding friction: MuJoCo's Coulomb friction coefficient ``friction`` on
  the wheel–ground contacts (elliptic cones).
* Contact softness: MuJoCo ``solref = (contact_timeconst, contact_dampratio)``
  on the ground geom; a larger time constant is a softer ground (more
  sinkage under the same load).
* Rolling resistance: a torque on the drive joint opposing the wheel's
  rolling rate ω_i, ``τ_rr,i = −c_rr · N_i · r · tanh(ω_i / ω_ε)``, where N_i
  is the wheel's current normal contact force (N), r the wheel radius (m),
  c_rr = ``rolling_resistance`` (dimensionless, force per normal load) and
  ω_ε = ``rolling_resistance_rate`` (rad/s) a smoothing rate that keeps the
  torque continuous at standstill.
* Grousers: ``grouser_count`` = n equally spaced grousers per wheel give a
  ripple with period (wheel circumference / n) in the distance rolled, i.e.
  the angular frequency n·ω_i. The drive torque ripple is
  ``τ_g,i = A_τ · (N_i / N_0) · sin(n·θ_i + ψ_i)`` and the vertical force
  ripple on the wheel ``F_g,i = A_F · (N_i / N_0) · sin(n·θ_i + ψ_i)``, with
  θ_i the wheel angle, N_0 the static load per wheel (a quarter of the
  rover's weight), A_τ = ``grouser_torque_amplitude`` (Nm),
  A_F = ``grouser_force_amplitude`` (N) and phases ψ_i drawn from the
  simulation seed. With the default 12 grousers and r = 0.1 m the ripple
  frequency is v·12 / (2π·0.1 m) ≈ 0.95 Hz at the paper's Exp. 1 speed of
  0.05 m/s.
"""

from __future__ import annotations

from collections.abc import Mapping
import dataclasses
import math

from rover_wbc.exceptions import ConfigError


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f'terrain.{name}: expected a finite number, got {value!r}')
    return float(value)


@dataclasses.dataclass(frozen=True)
class Terrain:
    """Wheel–ground contact parameters (see the module docstring for the models).

    Attributes:
        name: Preset name, or a user name for a tuned terrain.
        friction: Coulomb sliding friction coefficient μ, > 0.
        contact_timeconst: MuJoCo contact solref time constant, s, ≥ 0.002
            (at least twice a 1 ms physics step); larger = softer ground.
        contact_dampratio: MuJoCo contact solref damping ratio, > 0.
        rolling_resistance: Rolling resistance coefficient c_rr (force per
            normal load), ≥ 0.
        rolling_resistance_rate: Smoothing rate ω_ε of the rolling resistance
            at standstill, rad/s, > 0.
        grouser_count: Number of grousers per wheel n, ≥ 0 (0: no ripple).
        grouser_torque_amplitude: Drive torque ripple amplitude A_τ at the
            static wheel load, Nm, ≥ 0.
        grouser_force_amplitude: Vertical force ripple amplitude A_F at the
            static wheel load, N, ≥ 0.
    """

    name: str = 'rigid'
    friction: float = 1.0
    contact_timeconst: float = 0.02
    contact_dampratio: float = 1.0
    rolling_resistance: float = 0.0
    rolling_resistance_rate: float = 0.05
    grouser_count: int = 0
    grouser_torque_amplitude: float = 0.0
    grouser_force_amplitude: float = 0.0

    def __post_init__(self) -> None:
        """Validate every field.

        Raises:
            ConfigError: If a value is not finite or out of its range.
        """
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f'terrain.name: expected a non-empty string, got {self.name!r}')
        set_ = object.__setattr__
        for field, lower, strict in (
            ('friction', 0.0, True),
            ('contact_timeconst', 0.002, False),
            ('contact_dampratio', 0.0, True),
            ('rolling_resistance', 0.0, False),
            ('rolling_resistance_rate', 0.0, True),
            ('grouser_torque_amplitude', 0.0, False),
            ('grouser_force_amplitude', 0.0, False),
        ):
            value = _number(field, getattr(self, field))
            if value < lower or (strict and value == lower):
                relation = '>' if strict else '>='
                raise ConfigError(f'terrain.{field}: must be {relation} {lower}, got {value}')
            set_(self, field, value)
        count = self.grouser_count
        if isinstance(count, float) and count.is_integer():
            count = int(count)
        if isinstance(count, bool) or not isinstance(count, int) or count < 0:
            raise ConfigError(
                f'terrain.grouser_count: expected an integer >= 0, got {self.grouser_count!r}'
            )
        set_(self, 'grouser_count', count)

    @property
    def has_grousers(self) -> bool:
        """True if the grouser ripple is active (n > 0 and an amplitude > 0)."""
        return self.grouser_count > 0 and (
            self.grouser_torque_amplitude > 0.0 or self.grouser_force_amplitude > 0.0
        )

    def grouser_frequency(self, speed: float, wheel_radius: float) -> float:
        """Grouser ripple frequency, Hz, at path speed ``speed`` (m/s) for a wheel radius (m)."""
        return abs(speed) * self.grouser_count / (2.0 * math.pi * wheel_radius)

    def replace(self, **changes) -> Terrain:
        """Return a copy with some fields changed (validated).

        Raises:
            ConfigError: On an unknown field or an invalid value.
        """
        known = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise ConfigError(f'terrain: unknown parameters {unknown}; known are {sorted(known)}')
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """Return the fields as a plain dict."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping) -> Terrain:
        """Build a terrain from a preset name plus overrides.

        ``data['name']`` (default ``'rigid'``) selects the preset of
        :data:`TERRAINS` whose values the other keys override; an unknown
        name is allowed only if every field is given.

        Raises:
            ConfigError: On an unknown key, an unknown preset with missing
                fields or an invalid value.
        """
        if not isinstance(data, Mapping):
            raise ConfigError(f'terrain: expected a mapping, got {type(data).__name__}')
        data = dict(data)
        name = data.get('name', 'rigid')
        if name in TERRAINS:
            return TERRAINS[name].replace(**data)
        missing = sorted({f.name for f in dataclasses.fields(cls)} - set(data))
        if missing:
            raise ConfigError(
                f'terrain: {name!r} is not a preset ({sorted(TERRAINS)}) and the fields '
                f'{missing} are missing'
            )
        return cls(**data)


RIGID = Terrain(
    name='rigid',
    friction=1.0,
    contact_timeconst=0.02,
    contact_dampratio=1.0,
    rolling_resistance=0.0,
    grouser_count=0,
)
"""Hard floor: μ = 1.0, stiff contact, no rolling resistance, no grousers."""

SOIL = Terrain(
    name='soil',
    friction=0.6,
    contact_timeconst=0.05,
    contact_dampratio=1.0,
    rolling_resistance=0.08,
    rolling_resistance_rate=0.05,
    grouser_count=12,
    grouser_torque_amplitude=0.5,
    grouser_force_amplitude=10.0,
)
"""Loose soil: μ = 0.6, softer contact, c_rr = 0.08, 12 grousers (≈1 Hz at 0.05 m/s)."""

TERRAINS: dict = {'rigid': RIGID, 'soil': SOIL}
"""The terrain presets by name."""


def terrain_from_name(name: str) -> Terrain:
    """Return the preset ``name`` of :data:`TERRAINS`.

    Raises:
        ConfigError: If there is no such preset.
    """
    try:
        return TERRAINS[name]
    except (KeyError, TypeError):
        raise ConfigError(
            f'terrain: unknown preset {name!r}; presets are {sorted(TERRAINS)}'
        ) from None
