"""Parameters of the hardware bridge node and the backend they build.

:class:`BridgeSettings` holds the node's own parameters (the command
watchdog's ``watchdog.*`` are :class:`~rover_wbc.bridge.bridge_node.BridgeNode`'s);
:func:`declare_settings` declares them on a node (read-only: they choose the
hardware) and reads them back; :func:`build_backend` loads the two bus
configurations and the robot description and composes the
:class:`~rover_wbc.hardware.bridge.hardware_backend.HardwareBackend`.

Parameters (ROS names; defaults in parentheses):

* ``ethercat.config`` (``config/ethercat_bus.yaml``): the EtherCAT bus file;
* ``ethercat.interface`` (``''``): network interface, overriding the file's if set;
* ``arm_can.config`` (``config/arm_can.yaml``): the arm's CAN bus file
  (interface, channels, bit rate, arm rate);
* ``robot_description`` (``''``): a geometry YAML (``config/robot_description.yaml``)
  for the wheel odometry and the arm's gravity; empty: the built-in default;
* ``state_rate`` (1000.0 Hz): rate of ``joint_states`` / ``odom`` and of the
  command watchdog check;
* ``diagnostics_period`` (1.0 s): period of ``/diagnostics`` (also sent at
  once on every new fault);
* ``reset_timeout`` (10.0 s): longest time ``~/reset`` waits for the buses;
* ``arm_hold.stiffness`` / ``arm_hold.damping`` (Nm/rad, Nm·s/rad, six
  each) and ``arm_hold.gravity_compensation`` (true): the arm's safe hold.

Relative paths are looked up in the working directory, then in the installed
package's share directory (``share/rover_wbc/``).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import pathlib

from rover_wbc.exceptions import ConfigError, check_vector
from rover_wbc.hardware.bridge.arm_hold import DEFAULT_DAMPING, DEFAULT_STIFFNESS, ArmHold
from rover_wbc.hardware.bridge.hardware_backend import HardwareBackend
from rover_wbc.hardware.can_arm import ArmBusConfig, CanArmBus
from rover_wbc.hardware.ethercat import EtherCatMaster, load_bus_config
from rover_wbc.names import STEER_JOINTS

_LOG = logging.getLogger(__name__)


@dataclasses.dataclass(frozen=True)
class BridgeSettings:
    """The hardware bridge node's own parameters (see the module docstring).

    Attributes:
        ethercat_config: Path of the EtherCAT bus YAML.
        ethercat_interface: Network interface overriding the file's ('' keeps it).
        arm_config: Path of the arm CAN bus YAML.
        robot_description: Path of a geometry YAML, '' for the default geometry.
        state_rate: State publication and watchdog rate, Hz.
        diagnostics_period: Period of /diagnostics, s.
        reset_timeout: Longest wait of ~/reset, s.
        arm_hold_stiffness: Arm hold stiffness, Nm/rad, six values.
        arm_hold_damping: Arm hold damping, Nm·s/rad, six values.
        arm_hold_gravity_compensation: Add the arm's gravity torques to the hold.
    """

    ethercat_config: str = 'config/ethercat_bus.yaml'
    ethercat_interface: str = ''
    arm_config: str = 'config/arm_can.yaml'
    robot_description: str = ''
    state_rate: float = 1000.0
    diagnostics_period: float = 1.0
    reset_timeout: float = 10.0
    arm_hold_stiffness: tuple = DEFAULT_STIFFNESS
    arm_hold_damping: tuple = DEFAULT_DAMPING
    arm_hold_gravity_compensation: bool = True

    def __post_init__(self) -> None:
        """Check the values.

        Raises:
            ConfigError, ShapeError, NonFiniteError: On a bad value.
        """
        for name in ('state_rate', 'diagnostics_period', 'reset_timeout'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v <= 0.0:
                raise ConfigError(f'{name}: must be a finite number > 0, got {v!r}')
            object.__setattr__(self, name, float(v))
        if self.state_rate > 2000.0:
            raise ConfigError(f'state_rate: at most 2000 Hz, got {self.state_rate}')
        for name in ('ethercat_config', 'arm_config'):
            if not isinstance(getattr(self, name), str) or not getattr(self, name):
                raise ConfigError(f'{name}: must be a non-empty path, got {getattr(self, name)!r}')
        for name in ('arm_hold_stiffness', 'arm_hold_damping'):
            object.__setattr__(self, name, tuple(float(x) for x in check_vector(
                name, getattr(self, name), 6)))
        object.__setattr__(self, 'arm_hold_gravity_compensation',
                           bool(self.arm_hold_gravity_compensation))


_PARAMETERS = (
    # (ROS name, field, description)
    ('ethercat.config', 'ethercat_config', 'EtherCAT bus YAML (config/ethercat_bus.yaml)'),
    ('ethercat.interface', 'ethercat_interface',
     "EtherCAT network interface; '' uses the one in ethercat.config"),
    ('arm_can.config', 'arm_config', 'Arm CAN bus YAML (config/arm_can.yaml)'),
    ('robot_description', 'robot_description',
     "Robot geometry YAML for odometry and arm gravity; '' = built-in default"),
    ('state_rate', 'state_rate', 'joint_states/odom publication and watchdog rate, Hz'),
    ('diagnostics_period', 'diagnostics_period', '/diagnostics period, s'),
    ('reset_timeout', 'reset_timeout', 'Longest time ~/reset waits for the buses, s'),
    ('arm_hold.stiffness', 'arm_hold_stiffness', 'Arm safe-hold stiffness per joint, Nm/rad'),
    ('arm_hold.damping', 'arm_hold_damping', 'Arm safe-hold damping per joint, Nm s/rad'),
    ('arm_hold.gravity_compensation', 'arm_hold_gravity_compensation',
     'Add the arm gravity torques to the safe hold'),
)


def declare_settings(node, defaults: BridgeSettings | None = None) -> BridgeSettings:
    """Declare the settings on ``node`` (read-only parameters) and return their values.

    Args:
        node: An rclpy Node (values given in a params file or ``-p`` override the defaults).
        defaults: Default values (default ``BridgeSettings()``).

    Raises:
        ConfigError, ShapeError, NonFiniteError: On a bad value.
    """
    from rcl_interfaces.msg import ParameterDescriptor

    defaults = defaults or BridgeSettings()
    values = {}
    for ros_name, field, description in _PARAMETERS:
        default = getattr(defaults, field)
        if isinstance(default, tuple):
            default = [float(x) for x in default]
        param = node.declare_parameter(
            ros_name, default, ParameterDescriptor(description=description, read_only=True))
        value = param.value
        values[field] = tuple(value) if isinstance(value, list | tuple) else value
    return BridgeSettings(**values)


def resolve_path(path: str) -> pathlib.Path:
    """Return ``path`` itself if absolute or found from the working directory, else in share/.

    Raises:
        ConfigError: If the file is found nowhere.
    """
    p = pathlib.Path(path).expanduser()
    if p.is_absolute() or p.is_file():
        if not p.is_file():
            raise ConfigError(f'configuration file {p} does not exist')
        return p
    tried = [str(p.resolve())]
    try:
        from ament_index_python.packages import get_package_share_directory

        share = pathlib.Path(get_package_share_directory('rover_wbc')) / p
        if share.is_file():
            return share
        tried.append(str(share))
    except Exception:  # noqa: BLE001 - no ament index / package not installed
        pass
    source = pathlib.Path(__file__).resolve().parents[3] / p
    if source.is_file():
        return source
    tried.append(str(source))
    raise ConfigError(f'configuration file {path!r} not found (tried {", ".join(tried)})')


def build_backend(settings: BridgeSettings, *, arm_bus_factory=None) -> HardwareBackend:
    """Load the configurations and compose the (not yet started) hardware backend.

    Args:
        settings: The node's settings.
        arm_bus_factory: python-can bus factory of the arm (default: ``can.Bus``
            with the configured interface, channel and bit rate).

    Raises:
        ConfigError: On a bad or missing configuration (the bus-load check included).
    """
    from rover_wbc.description import RobotDescription
    from rover_wbc.steering_kinematics import SteeringKinematics
    from rover_wbc.whole_body_model import WholeBodyModel

    bus = load_bus_config(resolve_path(settings.ethercat_config))
    if settings.ethercat_interface:
        bus = bus.with_interface(settings.ethercat_interface)
    arm_config = ArmBusConfig.from_yaml(resolve_path(settings.arm_config))
    description = (RobotDescription.from_yaml(resolve_path(settings.robot_description))
                   if settings.robot_description else RobotDescription.default())
    kinematics = SteeringKinematics(description.geometry)
    model = WholeBodyModel(description) if settings.arm_hold_gravity_compensation else None
    hold = ArmHold(model, settings.arm_hold_stiffness, settings.arm_hold_damping,
                   [d.torque_limit_nm for d in arm_config.drives])
    backend = HardwareBackend(
        EtherCatMaster(bus),
        CanArmBus(arm_config, bus_factory=arm_bus_factory),
        kinematics,
        hold,
        arm_config.arm_period_s,
    )
    for message in limit_mismatches(backend, description.geometry):
        _LOG.warning("%s (the drives enforce the EtherCAT file's range)", message)
    return backend


def limit_mismatches(backend: HardwareBackend, geometry) -> list[str]:
    """Return the steering limits of the EtherCAT file that exceed the robot description's.

    Args:
        backend: The hardware backend.
        geometry: The :class:`~rover_wbc.description.RoverGeometry` of the controller.
    """
    lo, hi = geometry.steering_range
    out = []
    for name in STEER_JOINTS:
        lim = backend.ethercat.config.slave(name).limits
        if lim.position_min_rad is not None and (lim.position_min_rad < lo
                                                 or lim.position_max_rad > hi):
            out.append(f'{name}: EtherCAT position range [{lim.position_min_rad:g}, '
                       f"{lim.position_max_rad:g}] rad is wider than the description's "
                       f'steering_range [{lo:g}, {hi:g}] rad')
    return out
