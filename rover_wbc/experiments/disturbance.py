"""External pushes of the kind an operator applies in the paper's Exp. 3 (Fig. 18).

A :class:`WrenchPulse` is a force (and torque) on the platform or on the end
effector, expressed in the world/odom axes, that rises and falls smoothly
(sin² ramps) like a hand push; a :class:`PlatformHold` is an operator holding
the platform still (a strong damper on its true velocity); a
:class:`DisturbanceSchedule` sums them.
"""

from __future__ import annotations

import abc
import dataclasses
import math

import numpy as np

from rover_wbc.exceptions import ConfigError, check_vector

TARGETS = ('base', 'ee')
"""Where a wrench can act: the platform (base_link) or the end effector."""


def _check_timing(obj, name: str) -> None:
    if obj.target not in TARGETS:
        raise ConfigError(f'{name}.target: expected one of {TARGETS}, got {obj.target!r}')
    for field in ('t_start', 'duration', 'ramp'):
        v = float(getattr(obj, field))
        if not math.isfinite(v):
            raise ConfigError(f'{name}.{field}: not finite')
        object.__setattr__(obj, field, v)
    if obj.duration <= 0.0:
        raise ConfigError(f'{name}.duration must be > 0 s, got {obj.duration}')
    if obj.ramp < 0.0 or 2.0 * obj.ramp > obj.duration:
        raise ConfigError(
            f'{name}.ramp must be in [0, duration/2] = [0, {obj.duration / 2}] s, got {obj.ramp}'
        )


class Disturbance(abc.ABC):
    """A push that acts from ``t_start`` for ``duration`` seconds with sin² ramps.

    Subclasses are frozen dataclasses with the fields ``target`` ('base' or
    'ee'), ``t_start``, ``duration``, ``ramp`` (s) and ``label``.
    """

    target: str
    t_start: float
    duration: float
    ramp: float
    label: str
    needs_truth: bool = False
    """Whether :meth:`wrench` needs the ground truth of the plant."""

    @property
    def t_end(self) -> float:
        """Time the push ends, s."""
        return self.t_start + self.duration

    def scale(self, t: float) -> float:
        """Return the push profile in [0, 1] at time ``t`` (s)."""
        tau = t - self.t_start
        if tau <= 0.0 or tau >= self.duration:
            return 0.0
        if self.ramp == 0.0:
            return 1.0
        if tau < self.ramp:
            return math.sin(0.5 * math.pi * tau / self.ramp) ** 2
        if tau > self.duration - self.ramp:
            return math.sin(0.5 * math.pi * (self.duration - tau) / self.ramp) ** 2
        return 1.0

    @abc.abstractmethod
    def wrench(self, t: float, truth=None) -> np.ndarray:
        """Return the wrench (force, torque) (6,), N and Nm, world axes, at time ``t``.

        Args:
            t: Time, s.
            truth: The plant's :class:`~rover_wbc.experiments.experiment_plant.GroundTruth`
                (required when :attr:`needs_truth`).
        """

    @property
    def direction_world(self) -> np.ndarray:
        """Unit vector (3,) of the push direction in world axes (zero if undefined)."""
        return np.zeros(3)


@dataclasses.dataclass(frozen=True)
class WrenchPulse(Disturbance):
    """A push with a given force (and torque) profile.

    Attributes:
        target: 'base' (platform) or 'ee' (end effector).
        t_start: Time the push begins, s.
        duration: Total duration including the ramps, s (> 0).
        force_world: Peak force (3,), N, world axes.
        torque_world: Peak torque (3,), Nm, world axes.
        ramp: Rise and fall time, s (0 <= 2 ramp <= duration).
        label: Short label for plots (the paper's snapshot letters (a)-(h)).
    """

    target: str
    t_start: float
    duration: float
    force_world: np.ndarray
    torque_world: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    ramp: float = 0.3
    label: str = ''

    def __post_init__(self) -> None:
        """Validate the push; store read-only arrays."""
        _check_timing(self, 'WrenchPulse')
        object.__setattr__(self, 'force_world', check_vector('force_world', self.force_world, 3))
        object.__setattr__(
            self, 'torque_world', check_vector('torque_world', self.torque_world, 3)
        )

    def wrench(self, t: float, truth=None) -> np.ndarray:
        """Return the scaled force and torque (6,) at time ``t``."""
        s = self.scale(t)
        w = np.zeros(6)
        if s:
            w[:3] = s * self.force_world
            w[3:] = s * self.torque_world
        return w

    @property
    def direction_world(self) -> np.ndarray:
        """Direction of the force (3,)."""
        n = float(np.linalg.norm(self.force_world))
        return self.force_world / n if n > 0.0 else np.zeros(3)


@dataclasses.dataclass(frozen=True)
class PlatformHold(Disturbance):
    """An operator holding the platform still: a strong horizontal damper on the base.

    The force is ``-damping · v_xy`` (world axes, from the true platform
    velocity), clipped to ``force_max`` in norm and scaled by the ramps, so
    the platform is brought nearly to rest while the controller keeps
    pulling (paper Exp. 3, (e): "the operator manually stops the platform").

    Attributes:
        t_start: Time the hold begins, s.
        duration: Duration, s.
        damping: Damping coefficient, N s/m (> 0).
        force_max: Largest force the operator applies, N (> 0).
        ramp: Rise and fall time, s.
        label: Label for plots.
    """

    t_start: float
    duration: float
    damping: float = 3000.0
    force_max: float = 250.0
    ramp: float = 0.3
    label: str = ''
    target: str = 'base'
    needs_truth: bool = True

    def __post_init__(self) -> None:
        """Validate the hold."""
        _check_timing(self, 'PlatformHold')
        for field in ('damping', 'force_max'):
            v = float(getattr(self, field))
            if not (math.isfinite(v) and v > 0.0):
                raise ConfigError(f'PlatformHold.{field} must be > 0, got {v}')
            object.__setattr__(self, field, v)
        if self.target != 'base':
            raise ConfigError("PlatformHold acts on the platform only (target 'base')")

    def wrench(self, t: float, truth=None) -> np.ndarray:
        """Return the holding force (6,) from the true platform velocity.

        Raises:
            ConfigError: If ``truth`` is missing while the hold is active.
        """
        s = self.scale(t)
        w = np.zeros(6)
        if not s:
            return w
        if truth is None:
            raise ConfigError('PlatformHold needs the ground truth of the plant')
        theta = float(truth.xi_world_base[2])
        c, sn = math.cos(theta), math.sin(theta)
        vx, vy = truth.v_body_base[0], truth.v_body_base[1]
        f = -self.damping * np.array([c * vx - sn * vy, sn * vx + c * vy])
        n = float(np.linalg.norm(f))
        if n > self.force_max:
            f *= self.force_max / n
        w[:2] = s * f
        return w


@dataclasses.dataclass(frozen=True)
class DisturbanceSchedule:
    """A sequence of pushes.

    Attributes:
        pulses: The disturbances (:class:`Disturbance`), any order, may overlap.
    """

    pulses: tuple = ()

    def __post_init__(self) -> None:
        """Check the element types."""
        pulses = tuple(self.pulses)
        for p in pulses:
            if not isinstance(p, Disturbance):
                raise ConfigError(f'DisturbanceSchedule: expected a Disturbance, got {p!r}')
        object.__setattr__(self, 'pulses', pulses)

    def wrench(self, target: str, t: float, truth=None) -> np.ndarray:
        """Return the summed wrench (force then torque, (6,), N and Nm, world) on ``target``."""
        w = np.zeros(6)
        for p in self.pulses:
            if p.target == target and p.scale(t) > 0.0:
                w += p.wrench(t, truth)
        return w

    def needs_truth(self, t: float) -> bool:
        """Return whether a disturbance active at ``t`` needs the plant's ground truth."""
        return any(p.needs_truth and p.scale(t) > 0.0 for p in self.pulses)

    def active(self, t: float) -> bool:
        """Return whether any push acts at time ``t``."""
        return any(p.scale(t) > 0.0 for p in self.pulses)

    @property
    def last_end(self) -> float:
        """End time of the last push, s (-inf when there is none)."""
        return max((p.t_end for p in self.pulses), default=-math.inf)
