"""Values the arm backend hands to the bridge node: :class:`ArmStates` and :class:`FaultRecord`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rover_wbc.exceptions import ConfigError, ShapeError
from rover_wbc.names import ARM_JOINTS


@dataclass(frozen=True)
class FaultRecord:
    """One detected arm bus fault.

    Attributes:
        device: The faulty device, e.g. ``'j2n6s300_joint_3 (node 3 on can0)'``
            or ``'bus can0'``.
        bus: Channel of the bus the device is on.
        kind: One of ``'heartbeat_lost'``, ``'feedback_lost'``, ``'drive_fault'``,
            ``'drive_state'`` (a drive left OPERATION ENABLED by itself),
            ``'error_passive'``, ``'bus_off'``, ``'send_failed'``,
            ``'internal_error'`` (the cycle thread itself failed).
        detail: Human-readable detail (statusword, EMCY code, elapsed time).
        stamp_s: Time of detection, on the backend's clock, s.
        latency_s: For ``'heartbeat_lost'``: time from the last heartbeat to
            detection, s; otherwise 0.
    """

    device: str
    bus: str
    kind: str
    detail: str
    stamp_s: float
    latency_s: float = 0.0

    def message(self) -> str:
        """Return the fault as one line of text naming the device."""
        return f'{self.kind} on {self.device}: {self.detail}'


def _joint_vector(name: str, values) -> np.ndarray:
    a = np.array(values, dtype=np.float64)
    if a.shape != (len(ARM_JOINTS),):
        raise ShapeError(name, (len(ARM_JOINTS),), a.shape)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class ArmStates:
    """A snapshot of the arm joints, in :data:`rover_wbc.names.ARM_JOINTS` order.

    Attributes:
        stamp_s: ``time.monotonic()`` when the latest SYNC was sent, s; the
            feedback is the newest received (answering that SYNC or, if it
            has not arrived yet, the one before).
        position_rad: Joint positions, shape (6,), rad, read-only.
        velocity_rad_s: Joint velocities, shape (6,), rad/s, read-only.
        effort_nm: Joint torques measured by the drives, shape (6,), Nm, read-only.
        drive_states: CiA 402 power state name of each drive (``'unknown'``
            before the first statusword).
        faults: Faults detected since the last reset, oldest first.
        safe_mode: True while the arm is held in its safe mode (after a fault,
            until an explicit reset).
        names: Joint names, :data:`ARM_JOINTS`.
    """

    stamp_s: float
    position_rad: np.ndarray
    velocity_rad_s: np.ndarray
    effort_nm: np.ndarray
    drive_states: tuple[str, ...]
    faults: tuple[FaultRecord, ...] = ()
    safe_mode: bool = False
    names: tuple[str, ...] = ARM_JOINTS

    def __post_init__(self) -> None:
        """Check the shapes and make the arrays read-only copies."""
        if tuple(self.names) != ARM_JOINTS:
            raise ConfigError(f'ArmStates names must be {ARM_JOINTS}, got {self.names}')
        for name in ('position_rad', 'velocity_rad_s', 'effort_nm'):
            object.__setattr__(self, name, _joint_vector(name, getattr(self, name)))
        if len(self.drive_states) != len(ARM_JOINTS):
            raise ShapeError('drive_states', (len(ARM_JOINTS),), (len(self.drive_states),))
        object.__setattr__(self, 'drive_states', tuple(self.drive_states))
        object.__setattr__(self, 'faults', tuple(self.faults))

    def joint(self, name: str) -> tuple[float, float, float]:
        """Return ``(position_rad, velocity_rad_s, effort_nm)`` of one joint.

        Raises:
            ConfigError: If ``name`` is not an arm joint.
        """
        if name not in ARM_JOINTS:
            raise ConfigError(f'unknown arm joint {name!r}; expected one of {ARM_JOINTS}')
        k = ARM_JOINTS.index(name)
        return (float(self.position_rad[k]), float(self.velocity_rad_s[k]),
                float(self.effort_nm[k]))
