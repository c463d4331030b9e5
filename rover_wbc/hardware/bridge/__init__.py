"""The hardware bridge: the rover's EtherCAT wheel modules and CAN arm behind the bridge topics.

ROS-free parts: :class:`HardwareBackend` (a
:class:`~rover_wbc.bridge.robot_backend.RobotBackend` composing
:class:`~rover_wbc.hardware.ethercat.EtherCatMaster` and
:class:`~rover_wbc.hardware.can_arm.CanArmBus`), :class:`ArmHold` (the
arm's safe-stop hold), the bus reports and the node's settings. The node is
:mod:`rover_wbc.hardware.bridge.hardware_bridge_node` (import it explicitly;
it needs rclpy). See docs/hardware_bridge.md.
"""

from rover_wbc.hardware.bridge.arm_hold import ArmHold
from rover_wbc.hardware.bridge.bridge_settings import BridgeSettings, build_backend
from rover_wbc.hardware.bridge.bus_report import (
    BUSES,
    CAN_BUS,
    ETHERCAT_BUS,
    BusFaultReport,
    BusReport,
    BusState,
)
from rover_wbc.hardware.bridge.hardware_backend import HardwareBackend

__all__ = [
    'BUSES',
    'CAN_BUS',
    'ETHERCAT_BUS',
    'ArmHold',
    'BridgeSettings',
    'BusFaultReport',
    'BusReport',
    'BusState',
    'HardwareBackend',
    'build_backend',
]
