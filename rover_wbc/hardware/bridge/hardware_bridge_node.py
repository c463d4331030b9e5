"""hardware_bridge: the rover's EtherCAT wheel modules and CAN arm behind the bridge topics.

Run on the rover (root or CAP_NET_RAW for the EtherCAT raw socket, see
docs/hardware_bridge.md)::

    ros2 run rover_wbc hardware_bridge --ros-args --params-file config/hardware_bridge.yaml
    python -m rover_wbc.hardware.bridge.hardware_bridge_node --ros-args --params-file ...

Topics and types are exactly the simulator bridge's (both are a
:class:`~rover_wbc.bridge.bridge_node.BridgeNode`), so wbc_node runs
unchanged: ``joint_states`` (14 joints), ``odom`` (wheel odometry with
covariance) out; ``steering_command``, ``wheel_command``,
``arm_torque_command`` in; ``~/resume`` (std_srvs/Trigger). Added here:

* ``~/reset`` (std_srvs/Trigger): reset every faulted bus; succeeds only if
  no fault is left. It blocks the node while the buses come back (bounded by
  ``reset_timeout``; ``joint_states`` pause meanwhile, the bus threads keep
  the safe state). The watchdog stays tripped: call ``~/resume`` after it.
* ``/diagnostics`` (diagnostic_msgs/DiagnosticArray): one status per bus and
  one for the watchdog (:mod:`~rover_wbc.hardware.bridge.bridge_diagnostics`),
  every ``diagnostics_period`` and at once when a level may change (a
  fault, a reset, the safe stop, a watchdog trip, a waiting mode switch).

Loop: a timer at ``state_rate`` (1 kHz) publishes the newest sample (stamped
with its measurement time converted to ROS time), checks the backend for new
bus faults (a fault trips the watchdog, so leaving the safe stop needs
``~/reset`` and then ``~/resume``) and applies the commands through the
watchdog (``watchdog.timeout``, ``watchdog.auto_resume`` must stay false).
The buses are cycled by the backend's own threads, not by this timer.
"""

from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
import rclpy
from rclpy.executors import ExternalShutdownException
from std_srvs.srv import Trigger

from rover_wbc.bridge.bridge_node import BridgeNode
from rover_wbc.exceptions import ConfigError, RoverWbcError
from rover_wbc.hardware.bridge.bridge_diagnostics import (
    bus_status,
    fill_status,
    watchdog_level_and_message,
)
from rover_wbc.hardware.bridge.bridge_settings import (
    BridgeSettings,
    build_backend,
    declare_settings,
)
from rover_wbc.hardware.bridge.hardware_backend import HardwareBackend

NODE_NAME = 'hardware_bridge'
DEFAULT_WATCHDOG_TIMEOUT_S = 0.05
"""Default ``watchdog.timeout`` on hardware, s (50 wbc_node cycles)."""


class HardwareBridgeNode(BridgeNode):
    """The hardware bridge node (see the module docstring).

    Args:
        backend: A started hardware backend (the caller closes it), or None to
            build the backend from the node's parameters and start it (then
            :meth:`close` closes it; this is what :func:`main` does).
        settings: Defaults of the node's own parameters (a params file overrides them).
        node_name: ROS node name.
        **kwargs: Passed to rclpy's Node (namespace, parameter_overrides, ...).

    Raises:
        ConfigError: If ``backend`` is not a HardwareBackend, a parameter is
            invalid, or ``watchdog.auto_resume`` is true (not allowed on hardware).
        BusFaultError: If the backend built here fails its bring-up (naming the device).
    """

    def __init__(
        self,
        backend: HardwareBackend | None = None,
        settings: BridgeSettings | None = None,
        node_name: str = NODE_NAME,
        **kwargs,
    ) -> None:
        """Create the publishers, services and timers on top of the BridgeNode base."""
        if backend is not None and not isinstance(backend, HardwareBackend):
            raise ConfigError(f'backend: expected a HardwareBackend, got {type(backend).__name__}')
        self._settings_defaults = settings
        self._owned_backend: HardwareBackend | None = None
        self.settings = settings
        try:
            super().__init__(node_name, backend if backend is not None else self._make_backend,
                             watchdog_timeout=DEFAULT_WATCHDOG_TIMEOUT_S, auto_resume=False,
                             **kwargs)
            if self.watchdog.auto_resume:
                raise ConfigError('watchdog.auto_resume: must be false on hardware (only '
                                  '~/resume may leave a watchdog trip)')
            if backend is not None:
                self.settings = declare_settings(self, settings)
        except BaseException:
            self.close()
            raise
        self.add_on_set_parameters_callback(self._refuse_auto_resume)
        self._hw = self.backend
        self._pub_diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self._known_faults: tuple = ()
        self._health_key = None
        self.fault_trips = 0
        """Number of bus faults that tripped the watchdog."""
        self.create_timer(1.0 / self.settings.state_rate, self._on_cycle)
        self.create_timer(self.settings.diagnostics_period, self.publish_diagnostics)
        self.get_logger().info(
            f'hardware bridge up: EtherCAT on {self._hw.ethercat.config.interface} at '
            f'{1.0 / self._hw.period:g} Hz, arm at {1.0 / self._hw.arm_period:g} Hz; safe stop '
            f'until the first complete command set')

    def _make_backend(self, node) -> HardwareBackend:
        """Backend factory for BridgeNode: declare the settings, build and start the backend."""
        self.settings = declare_settings(self, self._settings_defaults)
        backend = build_backend(self.settings)
        backend.start()
        self._owned_backend = backend
        return backend

    def close(self) -> None:
        """Close the backend if this node built it (drives disabled, buses closed)."""
        backend, self._owned_backend = self._owned_backend, None
        if backend is not None:
            backend.close()

    # --- time base --------------------------------------------------------------------
    def state_stamp_ns(self, state) -> int:
        """Measurement time of ``state`` (``time.monotonic()`` s) on the node clock, ns."""
        age = max(0.0, time.monotonic() - state.stamp)
        return self.get_clock().now().nanoseconds - int(age * 1e9)

    # --- loop -------------------------------------------------------------------------
    def _on_cycle(self) -> None:
        self.publish_state(self._hw.read())
        faults = self._hw.faults()
        if faults != self._known_faults:
            for fault in faults:
                if fault not in self._known_faults:
                    self.fault_trips += 1
                    self.get_logger().error(f'{fault.message()}; safe stop, commands to '
                                            f'{fault.bus} stopped until ~/reset')
                    self.trip_watchdog(fault.message())
            self._known_faults = faults
        self.apply_commands()
        key = (self._hw.health_key(), self.watchdog.status)
        if key != self._health_key:
            self._health_key = key
            self.publish_diagnostics()

    # --- services ---------------------------------------------------------------------
    def _on_reset(self, request, response):
        if not self._hw.faults():
            response.success = True
            response.message = 'no bus fault to reset'
            return response
        self.get_logger().info('~/reset: resetting the faulted buses')
        ok, message = self._hw.reset(self.settings.reset_timeout)
        response.success = ok
        response.message = message + ('; call ~/resume to leave the safe stop' if ok else '')
        if ok:
            self.get_logger().info(f'~/reset succeeded: {message}')
        else:
            self.get_logger().error(f'~/reset failed: {message}')
        self._known_faults = self._hw.faults()
        self.publish_diagnostics()
        return response

    def _on_resume(self, request, response):
        """Leave the watchdog trip, but not while a bus fault is outstanding (~/reset first)."""
        faults = self._hw.faults()
        if faults:
            response.success = False
            response.message = ('cannot resume: ' + '; '.join(f.message() for f in faults)
                                + '; call ~/reset first')
            return response
        return super()._on_resume(request, response)

    def _refuse_auto_resume(self, params) -> SetParametersResult:
        for p in params:
            if p.name == 'watchdog.auto_resume' and bool(p.value):
                return SetParametersResult(
                    successful=False,
                    reason='watchdog.auto_resume must stay false on hardware: use ~/resume')
        return SetParametersResult(successful=True)

    # --- diagnostics ------------------------------------------------------------------
    def diagnostics(self) -> DiagnosticArray:
        """Return the current /diagnostics message (buses and watchdog)."""
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        name = self.get_name()
        for report in self._hw.reports():
            status = DiagnosticStatus()
            bus_status(status, KeyValue, name, report)
            msg.status.append(status)
        wd = DiagnosticStatus()
        level, message = watchdog_level_and_message(self.watchdog.status, self.watchdog.timeout)
        fill_status(wd, KeyValue, f'{name}: command watchdog', name, level, message, (
            ('status', self.watchdog.status.value), ('timeout_s', f'{self.watchdog.timeout:g}'),
            ('trips', str(self.watchdog.trip_count)),
            ('rejected_commands', str(self.rejected_commands)),
            ('applied_cycles', str(self.applied_commands)),
            ('safe_stop_cycles', str(self.safe_stop_cycles))))
        msg.status.append(wd)
        return msg

    def publish_diagnostics(self) -> None:
        """Publish /diagnostics now."""
        self._pub_diagnostics.publish(self.diagnostics())


def make_executor(context=None):
    """Return the executor the bridge spins in: rclpy's EventsExecutor where available.

    (1 kHz timers with p99 period 1.17 ms against 1.43 ms for the
    SingleThreadedExecutor, as measured for wbc_node.) Spin it with
    :func:`spin`: ``EventsExecutor.spin()`` of rclpy 7.1 runs no timer
    callbacks after the first one; ``spin_once()`` in a loop does.
    """
    try:
        from rclpy.experimental import EventsExecutor

        return EventsExecutor(context=context)
    except ImportError:  # pragma: no cover - older rclpy
        return rclpy.executors.SingleThreadedExecutor(context=context)


def spin(executor, context=None, stop=None) -> None:
    """Spin ``executor`` with ``spin_once`` until the context shuts down or ``stop`` is set.

    Args:
        executor: From :func:`make_executor`.
        context: The rclpy context (default: the global one).
        stop: Optional ``threading.Event`` that ends the loop.
    """
    while rclpy.ok(context=context) and (stop is None or not stop.is_set()):
        try:
            executor.spin_once(timeout_sec=0.05)
        except ExternalShutdownException:
            return
        except Exception:
            # A callback cut by a shutdown (SIGINT) fails to publish on the dead context:
            # that ends the loop quietly; anything else is a real error.
            if not rclpy.ok(context=context):
                return
            raise


def main(args=None) -> int:
    """Entry point of ``ros2 run rover_wbc hardware_bridge``; returns the exit status.

    Exit status 1 if the configuration is invalid or a bus fails its bring-up
    (the message names the file or the device).
    """
    rclpy.init(args=args)
    node = None
    try:
        try:
            node = HardwareBridgeNode()
        except RoverWbcError as exc:
            print(f'hardware_bridge: cannot start: {exc}', file=sys.stderr)
            return 1
        executor = make_executor()
        executor.add_node(node)
        try:
            spin(executor)
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        return 0
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == '__main__':
    sys.exit(main())
