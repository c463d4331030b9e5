"""Safety logic of wbc_node: input freshness, latched faults, safe stop, torque limits.

- :class:`InputWatchdog` knows, per input (joint_states, odom), when the last
  valid message was received, on a monotonic clock. It does not use message
  stamps: in lockstep simulation a stopped simulator also stops /clock, so
  only the wall clock shows that its messages stopped coming.
- :class:`SafetyMonitor` latches faults (stale input, non-finite or failed
  controller output, emergency stop). While any fault is latched the node is
  in safe stop (phase STOPPED, diagnostics ERROR); faults are cleared only
  by the ``~/reset_emergency_stop`` service, and only while the inputs are
  fresh.
- :func:`safe_stop_command` is the node's own safe-stop command, used when
  the controller cannot be run or cannot be trusted: steering holds its
  measured angles, the drives are commanded to zero rate, the arm gets pure
  joint damping τ = −D·η̇ (zero torque when the joint rates are unknown).
- :func:`enforce_torque_limits` clips every command to the configured torque
  limits, whatever produced it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
import dataclasses
import enum

import numpy as np

from rover_wbc.exceptions import ConfigError, check_vector
from rover_wbc.robot_state import N_ARM, N_WHEELS, PlatformMode, WholeBodyCommand


class Fault(enum.Enum):
    """Reasons for a safe stop."""

    STALE_JOINT_STATES = 'stale_joint_states'
    """No valid joint_states within the timeout."""
    STALE_ODOM = 'stale_odom'
    """No valid odom within the timeout."""
    NON_FINITE_OUTPUT = 'non_finite_output'
    """The controller produced a non-finite value."""
    CONTROLLER_ERROR = 'controller_error'
    """The controller raised an error."""
    EMERGENCY_STOP = 'emergency_stop'
    """The ~/emergency_stop service was called."""


class InputWatchdog:
    """Freshness of the node's inputs on a monotonic clock.

    Args:
        timeouts: Input name -> timeout in s (> 0). An input that has never
            been received is *waiting*, not stale: the node sends nothing
            before its first valid state anyway.

    Raises:
        ConfigError: On a non-positive or non-finite timeout.
    """

    def __init__(self, timeouts: Mapping[str, float]) -> None:
        self._timeouts: dict[str, float] = {}
        self._last: dict[str, float | None] = {}
        self.set_timeouts(timeouts)

    def set_timeouts(self, timeouts: Mapping[str, float]) -> None:
        """Replace the timeouts (s), keeping the receipt times."""
        for name, timeout in timeouts.items():
            if not np.isfinite(timeout) or timeout <= 0.0:
                raise ConfigError(f'timeout of {name!r} must be > 0 s, got {timeout!r}')
            self._timeouts[name] = float(timeout)
            self._last.setdefault(name, None)

    def timeout(self, name: str) -> float:
        """Return the timeout of input ``name``, s."""
        return self._timeouts[name]

    def feed(self, name: str, t_mono: float) -> None:
        """Record a valid message of input ``name`` received at monotonic time ``t_mono`` (s)."""
        self._last[name] = t_mono

    def forget(self) -> None:
        """Mark every input as never received."""
        for name in self._last:
            self._last[name] = None

    def received(self, name: str) -> bool:
        """Whether a valid message of ``name`` was ever received."""
        return self._last[name] is not None

    @property
    def all_received(self) -> bool:
        """Whether every input has been received at least once."""
        return all(t is not None for t in self._last.values())

    def age(self, name: str, t_mono: float) -> float:
        """Seconds since the last valid ``name`` message (inf if never received)."""
        last = self._last[name]
        return float('inf') if last is None else t_mono - last

    def stale(self, t_mono: float) -> list[str]:
        """Names of the inputs received before but not within their timeout."""
        return [
            name
            for name, last in self._last.items()
            if last is not None and t_mono - last > self._timeouts[name]
        ]


@dataclasses.dataclass(frozen=True)
class FaultRecord:
    """A latched fault.

    Attributes:
        fault: Which fault.
        reason: Human-readable detail.
        time: Monotonic time it was first raised, s.
    """

    fault: Fault
    reason: str
    time: float


class SafetyMonitor:
    """Latched faults; the node is in safe stop while any is latched."""

    def __init__(self) -> None:
        self._faults: dict[Fault, FaultRecord] = {}
        self._trips = 0

    @property
    def stopped(self) -> bool:
        """Whether any fault is latched (safe stop)."""
        return bool(self._faults)

    @property
    def faults(self) -> tuple[FaultRecord, ...]:
        """The latched faults, oldest first."""
        return tuple(self._faults.values())

    @property
    def trips(self) -> int:
        """How many faults were latched since start (a fault counts once until cleared)."""
        return self._trips

    def has(self, fault: Fault) -> bool:
        """Whether ``fault`` is latched."""
        return fault in self._faults

    def trip(self, fault: Fault, reason: str, t_mono: float) -> bool:
        """Latch ``fault``; return True if it was not latched before."""
        if fault in self._faults:
            return False
        self._faults[fault] = FaultRecord(fault, str(reason), float(t_mono))
        self._trips += 1
        return True

    def clear(self) -> tuple[FaultRecord, ...]:
        """Clear every latched fault; return the ones cleared."""
        cleared = self.faults
        self._faults.clear()
        return cleared

    def describe(self) -> str:
        """One line naming every latched fault and its reason ('' when none)."""
        return '; '.join(f'{r.fault.value}: {r.reason}' for r in self._faults.values())


def safe_stop_command(
    steering_angles,
    arm_velocity=None,
    arm_damping: float = 0.0,
    arm_torque_limits=None,
) -> WholeBodyCommand:
    """Return the node's safe-stop command.

    Steering holds ``steering_angles`` (rad, (4,)) with zero rate; the drives
    run in velocity mode at zero rate (the drives brake); the arm gets joint
    damping ``τ = −arm_damping · η̇`` (Nm, (6,)) clipped to
    ``arm_torque_limits`` (Nm, (6,)), or zero torque when ``arm_velocity`` is
    None (unknown).

    Raises:
        ShapeError, NonFiniteError: On bad array inputs.
        ConfigError: On a negative damping.
    """
    if not np.isfinite(arm_damping) or arm_damping < 0.0:
        raise ConfigError(f'arm_damping must be >= 0 Nm s/rad, got {arm_damping!r}')
    command = WholeBodyCommand.safe_stop(
        check_vector('steering_angles', steering_angles, N_WHEELS), PlatformMode.VELOCITY
    )
    if arm_velocity is None or arm_damping == 0.0:
        return command
    tau = -float(arm_damping) * check_vector('arm_velocity', arm_velocity, N_ARM)
    if arm_torque_limits is not None:
        limits = check_vector('arm_torque_limits', arm_torque_limits, N_ARM)
        tau = np.clip(tau, -limits, limits)
    return dataclasses.replace(command, arm_torques=tau)


def enforce_torque_limits(
    command: WholeBodyCommand, arm_limits: Sequence[float], wheel_limits: Sequence[float]
) -> tuple[WholeBodyCommand, bool]:
    """Clip the arm and wheel torques of ``command`` to ± their limits.

    Args:
        command: The command to check.
        arm_limits: Arm torque limits (6,), Nm, > 0.
        wheel_limits: Drive torque limits (4,), Nm, > 0.

    Returns:
        The command (the same object when nothing was clipped) and whether
        anything was clipped.
    """
    arm_limits = np.asarray(arm_limits)
    wheel_limits = np.asarray(wheel_limits)
    arm = command.arm_torques
    wheel = command.wheel_torques
    arm_over = bool((np.abs(arm) > arm_limits).any())
    wheel_over = bool((np.abs(wheel) > wheel_limits).any())
    if not (arm_over or wheel_over):
        return command, False
    return (
        dataclasses.replace(
            command,
            arm_torques=np.clip(arm, -arm_limits, arm_limits),
            wheel_torques=np.clip(wheel, -wheel_limits, wheel_limits),
            saturated=True,
        ),
        True,
    )
