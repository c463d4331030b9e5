"""EtherCAT master for the wheel-module drives (four steering CSP, four wheel CST/CSV).

The bridge node needs only what this package exports; see
docs/hardware_ethercat.md and :class:`EtherCatMaster` for the cycle API.
"""

from rover_wbc.hardware.ethercat.bus_config import (
    BusConfig,
    Limits,
    PdoEntry,
    PdoMap,
    Scaling,
    SlaveConfig,
    StartupSdo,
    default_config_path,
    load_bus_config,
)
from rover_wbc.hardware.ethercat.drive_states import (
    JOINT_ORDER,
    BusFault,
    CommandReport,
    DriveStates,
    DriveStatus,
    WheelMode,
)
from rover_wbc.hardware.ethercat.master import EtherCatMaster
from rover_wbc.hardware.ethercat.wheel_backend import WheelBackend

__all__ = [
    'JOINT_ORDER',
    'BusConfig',
    'BusFault',
    'CommandReport',
    'DriveStates',
    'DriveStatus',
    'EtherCatMaster',
    'Limits',
    'PdoEntry',
    'PdoMap',
    'Scaling',
    'SlaveConfig',
    'StartupSdo',
    'WheelBackend',
    'WheelMode',
    'default_config_path',
    'load_bus_config',
]
