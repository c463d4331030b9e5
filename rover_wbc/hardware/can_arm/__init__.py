"""The Jaco2 arm over CAN: CANopen CiA 402 drives in cyclic synchronous torque.

See docs/hardware_can.md for the protocol, the YAML format, the bus-load
arithmetic and the safety behaviour.
"""

from rover_wbc.hardware.can_arm.arm_backend import ArmBackend
from rover_wbc.hardware.can_arm.arm_bus_config import (
    JACO2_PEAK_TORQUE_NM,
    ArmBusConfig,
    CanBusConfig,
    JointDriveConfig,
)
from rover_wbc.hardware.can_arm.arm_states import ArmStates, FaultRecord
from rover_wbc.hardware.can_arm.bus_load import BusLoad, check_bus_loads, classic_frame_bits
from rover_wbc.hardware.can_arm.can_arm_bus import CanArmBus, CycleStats

__all__ = [
    'JACO2_PEAK_TORQUE_NM',
    'ArmBackend',
    'ArmBusConfig',
    'ArmStates',
    'BusLoad',
    'CanArmBus',
    'CanBusConfig',
    'CycleStats',
    'FaultRecord',
    'JointDriveConfig',
    'check_bus_loads',
    'classic_frame_bits',
]
