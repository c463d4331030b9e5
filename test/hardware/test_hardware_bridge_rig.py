"""Test rig of the hardware bridge node: emulated buses, the node in-process, a test client.

Not a test module itself (it defines no tests); the node tests and the
end-to-end test import it.

* EtherCAT: the emulated CiA 402 slaves of ``ethercat_emulator.py`` in their
  own process on a veth pair in a fresh network namespace (needs root and
  ``ip``; :func:`skip_reason` says why not).
* CAN: emulated CANopen drives of ``can_emulator.py`` on a python-can
  ``virtual`` channel. That interface does not cross processes, so the bridge
  node runs in the test process (its own executor thread, as ``main()``
  spins it), built by the production code path (:func:`build_backend` from
  YAML files and :class:`BridgeSettings`); no test-only code in the node.
* A client node (own executor thread) publishes the three commands at
  100 Hz and records ``joint_states``, ``odom`` and ``/diagnostics``.

Each rig uses its own rclpy context in the ROS domain given to it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
import re
import threading
import time
import uuid

import yaml

from rover_wbc.names import ARM_JOINTS, DRIVE_JOINTS, STEER_JOINTS

REPO = Path(__file__).resolve().parents[2]

ARM_TEST_TIMING = {'arm_rate_hz': 100.0, 'heartbeat_period_s': 0.010,
                   'heartbeat_timeout_s': 0.300, 'master_heartbeat_period_s': 0.010,
                   'drive_heartbeat_timeout_s': 0.400, 'watchdog_period_s': 0.005,
                   'enable_timeout_s': 2.0}
"""Arm bus timing of the rig: 100 Hz (the Jaco2 API's own rate) and heartbeat and feedback
timeouts with margin for a loaded 2-core machine, where the in-process CAN emulator shares
the GIL with the bridge, its buses and the DDS callbacks."""
ARMATURE = 0.2
"""Reflected rotor inertia per emulated arm joint of :func:`loaded_drives`, kg m²."""
STATE_RATE = 250.0
"""joint_states rate of the rig's bridge, Hz (production default 1000; less load here)."""


def skip_reason() -> str | None:
    """Return why the rig cannot run here (no netns/veth for the EtherCAT emulator), or None."""
    from ethercat_emulator import netns_unavailable_reason

    return netns_unavailable_reason()


def wait_for(predicate, timeout: float, period: float = 0.005):
    """Poll ``predicate`` until truthy (returned) or ``timeout`` s pass (last value returned)."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(period)


def ethercat_yaml(folder: Path) -> Path:
    """Write config/ethercat_bus.yaml with a 20 ms receive timeout (no frame lost on a stall)."""
    text = (REPO / 'config' / 'ethercat_bus.yaml').read_text()
    text, n = re.subn(r'(?m)^receive_timeout_us:\s*\d+', 'receive_timeout_us: 20000', text)
    assert n == 1
    path = folder / 'ethercat_bus.yaml'
    path.write_text(text)
    return path


def arm_yaml(folder: Path, channel: str, timing: dict) -> Path:
    """Write an arm_can YAML: the emulated drives' layout on a virtual ``channel``."""
    from can_emulator import arm_config_data

    data = arm_config_data({channel: ARM_JOINTS}, **timing)
    path = folder / 'arm_can.yaml'
    path.write_text(yaml.safe_dump({'arm_can': data}))
    return path


@dataclasses.dataclass
class Command:
    """What the client publishes (SI units, rover_wbc joint order)."""

    steering: tuple = (0.0, 0.0, 0.0, 0.0)
    wheel_mode: int = 0          # WheelCommand.MODE_TORQUE
    wheel_torque: tuple = (0.0, 0.0, 0.0, 0.0)
    wheel_velocity: tuple = (0.0, 0.0, 0.0, 0.0)
    arm: tuple = (0.0,) * 6


def loaded_drives(arm_config, q0) -> list:
    """Emulated CAN drives carrying the Jaco2's gravity and inertia (for closed-loop tests).

    Each joint integrates ``J_k dv/dt = tau - b v - g_k(q)`` with ``J_k`` the
    diagonal of the model's arm mass matrix at ``q0`` plus ``ARMATURE`` (the
    actuator's rotor inertia seen through its gearbox; without it the wrist
    joints' inertia of a few 1e-3 kg m² would make any 100 Hz torque loop
    unstable), ``b`` a viscous friction and ``g(q)`` the arm's gravity torques
    at the current angles of all six emulated joints (the coupling of the
    real arm's inertia is ignored). ``q0``: start angles, rad.
    """
    from can_emulator import EmulatedDrive

    from rover_wbc.description import RobotDescription
    from rover_wbc.hardware.bridge.arm_hold import ArmHold
    from rover_wbc.whole_body_model import WholeBodyModel

    model = WholeBodyModel(RobotDescription.default())
    model.update([0.0, 0.0, 0.0, *q0], [0.0] * 9)
    inertia = [float(model.M_nu[3 + k, 3 + k]) + ARMATURE for k in range(6)]
    gravity = ArmHold(model).gravity
    drives: list = []
    cache = {'sync': -1, 'g': None}
    cache_lock = threading.Lock()

    def load_torque(drive) -> float:
        with cache_lock:     # one gravity evaluation per SYNC for all six joints
            if cache['sync'] != drive.sync_count:
                cache['sync'] = drive.sync_count
                cache['g'] = gravity([d.position_rad for d in drives])
            return -float(cache['g'][drives.index(drive)])

    class LoadedDrive(EmulatedDrive):
        def _integrate(self) -> None:
            super()._integrate()      # the drive's own torque, as emulated
            dt_s = self.param(0x1006) * 1e-6 or 0.001
            load = load_torque(self)
            self.velocity_rad_s += load / self.inertia * dt_s
            self.position_rad += load / self.inertia * dt_s * dt_s

    for d, q, j in zip(arm_config.drives, q0, inertia, strict=True):
        drive = LoadedDrive(d.node_id, d.rated_torque_nm, d.counts_per_rev, inertia_kgm2=j,
                            friction_nms=0.5)
        drive.position_rad = float(q)
        drives.append(drive)
    return drives


def make_client(context, node_name: str = 'hardware_bridge_test_client'):
    """Return the test client node (see the module docstring)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from rover_wbc_msgs.msg import ArmTorqueCommand, SteeringCommand, WheelCommand

    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)

    class Client(Node):
        def __init__(self) -> None:
            super().__init__(node_name, context=context)
            self.lock = threading.Lock()
            self.command = Command()
            self.publishing = False
            self.joint_states = None
            self.joint_state_count = 0
            self.odom = None
            self.odom_count = 0
            self.diagnostics: list = []
            self._steer = self.create_publisher(SteeringCommand, 'steering_command', qos)
            self._wheel = self.create_publisher(WheelCommand, 'wheel_command', qos)
            self._arm = self.create_publisher(ArmTorqueCommand, 'arm_torque_command', qos)
            self.create_subscription(JointState, 'joint_states', self._on_js, qos)
            self.create_subscription(Odometry, 'odom', self._on_odom, qos)
            self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 50)
            self.create_timer(0.01, self._publish)

        def _on_js(self, msg) -> None:
            with self.lock:
                self.joint_states = msg
                self.joint_state_count += 1

        def _on_odom(self, msg) -> None:
            with self.lock:
                self.odom = msg
                self.odom_count += 1

        def _on_diag(self, msg) -> None:
            with self.lock:
                self.diagnostics.append(msg)

        def _publish(self) -> None:
            if not self.publishing:
                return
            c = self.command
            stamp = self.get_clock().now().to_msg()
            s = SteeringCommand(joint_names=list(STEER_JOINTS),
                                position=[float(v) for v in c.steering])
            w = WheelCommand(mode=c.wheel_mode, joint_names=list(DRIVE_JOINTS),
                             torque=[float(v) for v in c.wheel_torque],
                             velocity=[float(v) for v in c.wheel_velocity])
            a = ArmTorqueCommand(joint_names=list(ARM_JOINTS), effort=[float(v) for v in c.arm])
            for msg, pub in ((s, self._steer), (w, self._wheel), (a, self._arm)):
                msg.header.stamp = stamp
                pub.publish(msg)

        def statuses(self, since: int = 0) -> list:
            """Every DiagnosticStatus received (from message ``since`` on)."""
            with self.lock:
                return [s for m in self.diagnostics[since:] for s in m.status]

        def call(self, name: str, timeout: float = 15.0):
            """Call the bridge's std_srvs/Trigger service ``name`` and return the response."""
            from std_srvs.srv import Trigger

            client = self.create_client(Trigger, f'/hardware_bridge/{name}')
            try:
                if not client.wait_for_service(timeout_sec=5.0):
                    raise TimeoutError(f'service /hardware_bridge/{name} not available')
                future = client.call_async(Trigger.Request())
                if not wait_for(future.done, timeout):
                    raise TimeoutError(f'/hardware_bridge/{name} did not answer')
                return future.result()
            finally:
                self.destroy_client(client)

    return Client()


class _Spinner:
    """An executor spun in a daemon thread with the bridge's own spin loop (spin_once)."""

    def __init__(self, executor, node, context) -> None:
        self.executor = executor
        self.context = context
        executor.add_node(node)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        from rover_wbc.hardware.bridge.hardware_bridge_node import spin

        try:
            spin(self.executor, self.context, self._stop)
        except Exception:  # noqa: BLE001 - the context was shut down while spinning
            pass

    def stop(self) -> None:
        self._stop.set()
        self.thread.join(timeout=3.0)
        self.executor.shutdown(timeout_sec=1.0)


class BridgeRig:
    """Emulated EtherCAT slaves and CAN drives, the bridge node, a client (see the module doc).

    Attributes:
        ecat: The EtherCAT emulator (``ethercat_emulator.EmulatedBus``).
        can: The emulated CAN bus (``can_emulator.EmulatedBus``).
        drives: The emulated CAN drives, ARM_JOINTS order.
        backend: The started HardwareBackend.
        node: The HardwareBridgeNode.
        client: The test client node.
        context: The rig's rclpy context.
    """

    def __init__(self, folder: Path, domain: int, watchdog_timeout: float = 0.25,
                 with_client: bool = True, arm_q0=None, arm_timing: dict | None = None) -> None:
        """Build everything; on any failure what was built is closed again.

        ``arm_q0``: start angles of gravity-loaded emulated arm joints
        (:func:`loaded_drives`); None for the plain emulated drives at zero.
        ``arm_timing``: overrides of :data:`ARM_TEST_TIMING`.
        """
        self._closers: list = []
        try:
            self._build(Path(folder), domain, watchdog_timeout, with_client, arm_q0,
                        dict(ARM_TEST_TIMING, **(arm_timing or {})))
        except BaseException:
            self.close()
            raise

    def _build(self, folder: Path, domain: int, watchdog_timeout: float,
               with_client: bool, arm_q0, arm_timing: dict) -> None:
        from can_emulator import EmulatedBus as CanBus
        from can_emulator import EmulatedDrive
        from ethercat_emulator import EmulatedBus as EcatBus
        from ethercat_emulator import specs_from_config
        import rclpy
        from rclpy.parameter import Parameter

        from rover_wbc.hardware.bridge import BridgeSettings, build_backend
        from rover_wbc.hardware.bridge.hardware_bridge_node import (
            HardwareBridgeNode,
            make_executor,
        )
        from rover_wbc.hardware.can_arm import ArmBusConfig
        from rover_wbc.hardware.ethercat import load_bus_config

        ecat_path = ethercat_yaml(folder)
        self.ethercat_config = load_bus_config(ecat_path)
        self.ecat = EcatBus(specs_from_config(self.ethercat_config))
        self._closers.append(self.ecat.close)
        channel = f'hb-{uuid.uuid4().hex[:8]}'
        arm_path = arm_yaml(folder, channel, arm_timing)
        self.arm_config = ArmBusConfig.from_yaml(arm_path)
        if arm_q0 is None:
            self.drives = [EmulatedDrive(d.node_id, d.rated_torque_nm, d.counts_per_rev)
                           for d in self.arm_config.drives]
        else:
            self.drives = loaded_drives(self.arm_config, arm_q0)
        self.can = CanBus(channel, self.drives)
        self._closers.append(self.can.close)
        self.settings = BridgeSettings(ethercat_config=str(ecat_path),
                                       ethercat_interface=self.ecat.interface,
                                       arm_config=str(arm_path), diagnostics_period=0.25,
                                       state_rate=STATE_RATE)
        self.backend = build_backend(self.settings)
        self.backend.start()
        self._closers.append(self.backend.close)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self._closers.append(lambda: self.context.ok() and rclpy.shutdown(context=self.context))
        self.node = HardwareBridgeNode(
            self.backend, self.settings, context=self.context,
            parameter_overrides=[Parameter('watchdog.timeout', value=float(watchdog_timeout))])
        self._closers.append(self.node.destroy_node)
        self._bridge_spin = _Spinner(make_executor(self.context), self.node, self.context)
        self._closers.append(self._bridge_spin.stop)
        self.client = None
        if with_client:
            from rclpy.executors import SingleThreadedExecutor

            self.client = make_client(self.context)
            self._closers.append(self.client.destroy_node)
            self._client_spin = _Spinner(SingleThreadedExecutor(context=self.context),
                                         self.client, self.context)
            self._closers.append(self._client_spin.stop)

    def close(self) -> None:
        """Close everything built, in reverse order; never raises."""
        while self._closers:
            closer = self._closers.pop()
            try:
                closer()
            except Exception:  # noqa: BLE001 - keep closing the rest
                pass

    # --- helpers for the tests ---------------------------------------------------------
    def emulated_ethercat(self) -> dict:
        """Per-slave status of the EtherCAT emulator."""
        return self.ecat.status()

    def counts_per_rad(self, joint: str) -> float:
        """Return the encoder counts per joint radian of an EtherCAT joint."""
        return self.ethercat_config.slave(joint).scaling.counts_per_rad

    def wait_running(self, timeout: float = 5.0) -> bool:
        """Wait until the bridge applies the client's commands."""
        return wait_for(lambda: not self.backend.safe_stopped and
                        self.node.applied_commands > 20, timeout)
