"""Checked per-channel command values of a bridge, parsed from the three command messages.

A bridge receives steering, wheel and arm commands on three topics; each
message is checked (joint names, sizes, finiteness, mode) and converted into
one of the frozen values below, reordered to the rover_wbc joint order. The
parsers take the message objects duck-typed (any object with the message's
fields), so they run without ROS in tests.

Rules (rover_wbc_msgs/msg/*.msg):

* ``joint_names`` must hold exactly the channel's joints (any order; the
  values are reordered to ``STEER_JOINTS`` / ``DRIVE_JOINTS`` /
  ``ARM_JOINTS``).
* The value arrays must have one entry per name; optional arrays
  (steering ``velocity``, the unused one of wheel ``torque``/``velocity``)
  may be empty (zeros are used).
* Every value must be finite.

Every violation raises :class:`~rover_wbc.exceptions.MessageError` (or
:class:`~rover_wbc.exceptions.NonFiniteError`) naming the field.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rover_wbc.exceptions import MessageError, NonFiniteError, read_only
from rover_wbc.names import ARM_JOINTS, DRIVE_JOINTS, STEER_JOINTS
from rover_wbc.robot_state import PlatformMode, WholeBodyCommand

WHEEL_MODE_TORQUE = 0
"""rover_wbc_msgs/WheelCommand.MODE_TORQUE."""
WHEEL_MODE_VELOCITY = 1
"""rover_wbc_msgs/WheelCommand.MODE_VELOCITY."""


@dataclasses.dataclass(frozen=True)
class SteeringSetpoint:
    """Steering set points (order ``STEER_JOINTS``).

    Attributes:
        stamp_ns: header.stamp of the message, integer ns.
        angles: Steering angles, rad, shape (4,).
        rates: Steering rate feed-forward, rad/s, shape (4,) (zeros if none).
    """

    stamp_ns: int
    angles: np.ndarray
    rates: np.ndarray


@dataclasses.dataclass(frozen=True)
class DriveSetpoint:
    """Drive commands (order ``DRIVE_JOINTS``).

    Attributes:
        stamp_ns: header.stamp of the message, integer ns.
        mode: Torque or velocity mode.
        torques: Drive torques, Nm, shape (4,) (zeros if not given).
        rates: Wheel rates, rad/s, shape (4,) (zeros if not given).
    """

    stamp_ns: int
    mode: PlatformMode
    torques: np.ndarray
    rates: np.ndarray


@dataclasses.dataclass(frozen=True)
class ArmSetpoint:
    """Arm joint torques (order ``ARM_JOINTS``).

    Attributes:
        stamp_ns: header.stamp of the message, integer ns.
        torques: Joint torques, Nm, shape (6,).
    """

    stamp_ns: int
    torques: np.ndarray


def stamp_ns(header) -> int:
    """Return a std_msgs/Header's stamp as integer nanoseconds."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _order(what: str, names, expected: tuple) -> np.ndarray:
    names = list(names)
    if sorted(names) != sorted(expected) or len(names) != len(expected):
        raise MessageError(
            f'{what}.joint_names: expected exactly {list(expected)} (any order), got {names}'
        )
    index = {n: i for i, n in enumerate(names)}
    return np.array([index[n] for n in expected], dtype=np.intp)


def _values(what: str, values, order: np.ndarray, optional: bool) -> np.ndarray:
    a = np.asarray(values, dtype=np.float64).reshape(-1)
    n = order.size
    if a.size == 0 and optional:
        return read_only(np.zeros(n))
    if a.size != n:
        need = f'{n} values' + (' or none' if optional else '')
        raise MessageError(f'{what}: expected {need} (one per joint name), got {a.size}')
    if not np.isfinite(a).all():
        raise NonFiniteError(what, tuple((int(i),) for i in np.flatnonzero(~np.isfinite(a))))
    return read_only(a[order])


def steering_from_msg(msg) -> SteeringSetpoint:
    """Parse a rover_wbc_msgs/SteeringCommand (see the module rules).

    Raises:
        MessageError, NonFiniteError: On a malformed message.
    """
    order = _order('steering_command', msg.joint_names, STEER_JOINTS)
    return SteeringSetpoint(
        stamp_ns=stamp_ns(msg.header),
        angles=_values('steering_command.position', msg.position, order, optional=False),
        rates=_values('steering_command.velocity', msg.velocity, order, optional=True),
    )


def drive_from_msg(msg) -> DriveSetpoint:
    """Parse a rover_wbc_msgs/WheelCommand (see the module rules).

    Raises:
        MessageError, NonFiniteError: On a malformed message or an unknown mode.
    """
    order = _order('wheel_command', msg.joint_names, DRIVE_JOINTS)
    mode_code = int(msg.mode)
    if mode_code == WHEEL_MODE_TORQUE:
        mode = PlatformMode.TORQUE
    elif mode_code == WHEEL_MODE_VELOCITY:
        mode = PlatformMode.VELOCITY
    else:
        raise MessageError(
            f'wheel_command.mode: expected {WHEEL_MODE_TORQUE} (torque) or '
            f'{WHEEL_MODE_VELOCITY} (velocity), got {mode_code}'
        )
    torque_optional = mode is not PlatformMode.TORQUE
    return DriveSetpoint(
        stamp_ns=stamp_ns(msg.header),
        mode=mode,
        torques=_values('wheel_command.torque', msg.torque, order, optional=torque_optional),
        rates=_values('wheel_command.velocity', msg.velocity, order, optional=not torque_optional),
    )


def arm_from_msg(msg) -> ArmSetpoint:
    """Parse a rover_wbc_msgs/ArmTorqueCommand (see the module rules).

    Raises:
        MessageError, NonFiniteError: On a malformed message.
    """
    order = _order('arm_torque_command', msg.joint_names, ARM_JOINTS)
    return ArmSetpoint(
        stamp_ns=stamp_ns(msg.header),
        torques=_values('arm_torque_command.effort', msg.effort, order, optional=False),
    )


def combine(
    steering: SteeringSetpoint, drive: DriveSetpoint, arm: ArmSetpoint
) -> WholeBodyCommand:
    """Combine the three channels into one :class:`WholeBodyCommand`."""
    return WholeBodyCommand(
        steering_angles=steering.angles,
        steering_rates=steering.rates,
        platform_mode=drive.mode,
        wheel_torques=drive.torques,
        wheel_rates=drive.rates,
        arm_torques=arm.torques,
    )
