"""``/diagnostics`` of the hardware bridge: one status per bus and one for the command watchdog.

Statuses (diagnostic_msgs/DiagnosticStatus), names prefixed by the node name:

* ``<node>: EtherCAT wheel modules`` (hardware_id: the network interface),
* ``<node>: CAN arm`` (hardware_id: the CAN channel(s)): level ERROR while
  the bus is faulted, the message naming the device (``ethercat fault on
  drive_fl: ...``); WARN in the safe stop or with a warning (a wheel-mode
  switch waiting for standstill); OK while running;
* ``<node>: command watchdog``: WARN while tripped (the message says to call
  ``~/resume``), OK otherwise.

The functions take the message classes' instances duck-typed, so they can be
tested without ROS.
"""

from __future__ import annotations

from rover_wbc.bridge.command_watchdog import WatchdogStatus
from rover_wbc.hardware.bridge.bus_report import ETHERCAT_BUS, BusReport, BusState

OK, WARN, ERROR, STALE = b'\x00', b'\x01', b'\x02', b'\x03'
"""diagnostic_msgs/DiagnosticStatus levels (byte values, as rclpy takes them)."""

_TITLES = {ETHERCAT_BUS: 'EtherCAT wheel modules'}


def bus_level_and_message(report: BusReport) -> tuple[bytes, str]:
    """Return the diagnostic level and message of one bus report."""
    if report.fault is not None:
        return ERROR, report.fault.message() + '; commands stopped until ~/reset'
    if report.state is BusState.RESETTING:
        return WARN, 'reset in progress'
    if report.state is BusState.STOPPED:
        return STALE, 'not running'
    if report.warning:
        return WARN, report.warning
    if report.state is BusState.SAFE_STOP:
        return WARN, 'safe stop (steering holds, wheels zero, arm holds its pose)'
    return OK, 'running'


def watchdog_level_and_message(status: WatchdogStatus, timeout_s: float) -> tuple[bytes, str]:
    """Return the diagnostic level and message of the command watchdog."""
    if status is WatchdogStatus.TRIPPED:
        return WARN, (f'tripped: a command channel was older than {timeout_s:g} s; safe stop '
                      'until ~/resume')
    if status is WatchdogStatus.WAITING:
        return OK, 'waiting for the first steering, wheel and arm commands'
    return OK, 'commands fresh'


def fill_status(status, key_value_type, name: str, hardware_id: str, level: bytes,
                message: str, values) -> None:
    """Fill a diagnostic_msgs/DiagnosticStatus (``values``: (key, value) string pairs)."""
    status.name = name
    status.hardware_id = hardware_id
    status.level = level
    status.message = message
    status.values = [key_value_type(key=str(k), value=str(v)) for k, v in values]


def bus_status(status, key_value_type, node_name: str, report: BusReport) -> None:
    """Fill ``status`` from a bus report (the fault's device and reason as values too)."""
    level, message = bus_level_and_message(report)
    values = [('state', report.state.value)]
    if report.fault is not None:
        values += [('device', report.fault.device), ('reason', report.fault.reason)]
    values += list(report.values)
    title = _TITLES.get(report.bus, 'CAN arm')
    fill_status(status, key_value_type, f'{node_name}: {title}', report.hardware_id, level,
                message, values)
