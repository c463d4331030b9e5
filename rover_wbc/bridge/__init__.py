"""The interface shared by the MuJoCo and the hardware bridges.

ROS-free parts (importable without rclpy):

* :class:`RobotBackend`: abstract backend (read state, write commands,
  safe stop, cycle);
* :class:`JointStateSample`, :class:`OdometrySample`, :class:`BackendState`:
  the frozen values a backend reports;
* :class:`CommandWatchdog`: stale commands mean the safe stop;
* :mod:`rover_wbc.bridge.setpoints`: checked parsing of the three command
  messages; :mod:`rover_wbc.bridge.state_messages`: filling JointState and
  Odometry messages.

The rclpy base node is :class:`rover_wbc.bridge.bridge_node.BridgeNode`
(import it explicitly; it needs rclpy and rover_wbc_msgs).
"""

from rover_wbc.bridge.backend_state import BackendState, JointStateSample, OdometrySample
from rover_wbc.bridge.command_watchdog import (
    COMMAND_CHANNELS,
    CommandWatchdog,
    WatchdogCheck,
    WatchdogStatus,
)
from rover_wbc.bridge.robot_backend import RobotBackend
from rover_wbc.bridge.setpoints import ArmSetpoint, DriveSetpoint, SteeringSetpoint

__all__ = [
    'COMMAND_CHANNELS',
    'ArmSetpoint',
    'BackendState',
    'CommandWatchdog',
    'DriveSetpoint',
    'JointStateSample',
    'OdometrySample',
    'RobotBackend',
    'SteeringSetpoint',
    'WatchdogCheck',
    'WatchdogStatus',
]
