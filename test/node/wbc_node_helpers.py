"""Helpers of the wbc_node process tests: start the node, a fake bridge, a probe node.

Everything runs on real DDS in the test's own ROS domain. The test process
spins its nodes in one background thread (SingleThreadedExecutor); the test
body waits on what the callbacks collected with :func:`wait_for`.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from rover_wbc.names import ALL_JOINTS
from rover_wbc_msgs.msg import (
    ArmTorqueCommand,
    ControllerState,
    GoalStatus,
    SteeringCommand,
    WheelCommand,
)

REPO = Path(__file__).resolve().parents[2]
INSTALLED = REPO / 'install' / 'rover_wbc' / 'lib' / 'rover_wbc'
KINOVA_HOME = tuple(math.radians(a) for a in (275.0, 167.5, 57.5, 241.0, 83.0, 75.0))
"""Jaco2 'home' pose (as sim_bridge starts the arm), rad."""
RELIABLE = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


def executable(name: str, module: str) -> list[str]:
    """Return the command of an installed executable, or ``python -m module`` until installed."""
    path = INSTALLED / name
    if path.exists():
        return [str(path)]
    return [sys.executable, '-m', module]


def _param_arg(name: str, value) -> str:
    if isinstance(value, bool):
        text = 'true' if value else 'false'
    elif isinstance(value, list | tuple):
        text = '[' + ', '.join(repr(float(v)) if isinstance(v, float) else str(v)
                               for v in value) + ']'
    else:
        text = str(value)
    return f'{name}:={text}'


def start_process(command: list[str], params: dict, log_path: Path, params_file=None,
                  domain: int | None = None) -> subprocess.Popen:
    """Start a ROS node process with ``-p`` parameters; its output goes to ``log_path``."""
    args = list(command) + ['--ros-args']
    if params_file is not None:
        args += ['--params-file', str(params_file)]
    for name, value in params.items():
        args += ['-p', _param_arg(name, value)]
    env = dict(os.environ)
    if domain is not None:
        env['ROS_DOMAIN_ID'] = str(domain)
    env['PYTHONUNBUFFERED'] = '1'
    # The installed executable, but the working tree's code (the install is a copy that a
    # rebuild refreshes; the tests check the sources they sit next to).
    env['PYTHONPATH'] = os.pathsep.join([str(REPO)] + [p for p in
                                                       env.get('PYTHONPATH', '').split(os.pathsep)
                                                       if p])
    log = open(log_path, 'wb')  # noqa: SIM115 - closed by stop_process
    proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=REPO)
    proc.log_file = log
    proc.log_path = log_path
    return proc


def stop_process(proc: subprocess.Popen, timeout: float = 5.0) -> int:
    """Stop a started process (SIGINT, then SIGKILL) and return its exit status."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout)
    proc.log_file.close()
    return proc.returncode


def log_text(proc) -> str:
    """Return what the process has written so far."""
    proc.log_file.flush()
    return Path(proc.log_path).read_text(errors='replace')


def wait_for(predicate, timeout: float, period: float = 0.02):
    """Poll ``predicate`` until it returns a truthy value (returned) or ``timeout`` s pass."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            return value
        time.sleep(period)


def command_values(msg) -> list[float]:
    """Return every float a command message carries."""
    if isinstance(msg, SteeringCommand):
        return list(msg.position) + list(msg.velocity)
    if isinstance(msg, WheelCommand):
        return list(msg.torque) + list(msg.velocity)
    return list(msg.effort)


def state_values(msg: ControllerState) -> list[float]:
    """Return every float a ControllerState carries."""
    out = list(msg.task_error) + list(msg.joint_error) + list(msg.velocity_error)
    out += [msg.lyapunov, msg.lyapunov_kinetic, msg.lyapunov_potential,
            msg.lyapunov_null_space, msg.beta_ref, msg.kappa_ref, msg.v_ref, msg.beta,
            msg.kappa, msg.v, msg.period_p50, msg.period_p99, msg.period_max,
            msg.compute_p50, msg.compute_p99]
    for pose in (msg.ee_pose, msg.ee_pose_desired):
        out += [pose.position.x, pose.position.y, pose.position.z, pose.orientation.x,
                pose.orientation.y, pose.orientation.z, pose.orientation.w]
    return out


class Probe(Node):
    """Test-side node: records everything wbc_node publishes, calls its services.

    Every received command and state message is checked for non-finite
    values as it arrives; :attr:`non_finite` lists the offenders.
    """

    def __init__(self, context, wbc_name: str = 'wbc_node') -> None:
        super().__init__('wbc_test_probe', context=context)
        self.lock = threading.Lock()
        self.commands = {'steering': [], 'wheel': [], 'arm': []}
        self.states: list[ControllerState] = []
        self.goal_status: list[GoalStatus] = []
        self.diagnostics: list = []
        self.non_finite: list[str] = []
        for key, cls, topic in (('steering', SteeringCommand, 'steering_command'),
                                ('wheel', WheelCommand, 'wheel_command'),
                                ('arm', ArmTorqueCommand, 'arm_torque_command')):
            self.create_subscription(cls, topic, self._command_cb(key), RELIABLE)
        self.create_subscription(ControllerState, 'controller_state', self._on_state, RELIABLE)
        self.create_subscription(GoalStatus, 'goal_status', self._on_goal_status, RELIABLE)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, RELIABLE)
        self.params = AsyncParameterClient(self, wbc_name)
        self._wbc = wbc_name

    def _command_cb(self, key):
        def cb(msg):
            values = command_values(msg)
            with self.lock:
                if not all(math.isfinite(v) for v in values):
                    self.non_finite.append(f'{key}: {values}')
                self.commands[key].append(msg)
        return cb

    def _on_state(self, msg):
        with self.lock:
            if not all(math.isfinite(v) for v in state_values(msg)):
                self.non_finite.append(f'controller_state: {state_values(msg)}')
            self.states.append(msg)

    def _on_goal_status(self, msg):
        with self.lock:
            self.goal_status.append(msg)

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name.startswith('wbc_node'):
                with self.lock:
                    self.diagnostics.append(
                        (status.level, status.message, {kv.key: kv.value for kv in status.values})
                    )

    def count(self, key: str) -> int:
        """Return the number of ``key`` commands received."""
        with self.lock:
            return len(self.commands[key])

    def last_state(self) -> ControllerState | None:
        """Return the latest ControllerState (None before the first)."""
        with self.lock:
            return self.states[-1] if self.states else None

    def last_diagnostics(self):
        """Return the latest wbc_node diagnostics (level, message, values) or None."""
        with self.lock:
            return self.diagnostics[-1] if self.diagnostics else None

    def call(self, srv_type, name: str, request, timeout: float = 5.0):
        """Call service ``name`` of wbc_node (``~/name``) and return the response."""
        client = self.create_client(srv_type, f'/{self._wbc}/{name}')
        try:
            if not client.wait_for_service(timeout_sec=timeout):
                raise TimeoutError(f'service /{self._wbc}/{name} not available')
            future = client.call_async(request)
            if not wait_for(future.done, timeout):
                raise TimeoutError(f'service /{self._wbc}/{name} did not answer')
            return future.result()
        finally:
            self.destroy_client(client)

    def wait_future(self, future, timeout: float = 5.0):
        """Wait for an rclpy future (spun by the background executor) and return its result."""
        if not wait_for(future.done, timeout):
            raise TimeoutError('no answer')
        return future.result()


class FakeBridge(Node):
    """Publishes joint_states and odom of a rover at rest, at ``rate`` Hz, stamped now.

    Attributes:
        publishing: Set False to stop publishing (the bridge "dies").
        arm_q: Arm joint angles published, rad.
        mutate: Optional function applied to each JointState before it is sent.
        sent_stamps: Stamps (ns) of the joint states sent.
    """

    def __init__(self, context, rate: float = 200.0) -> None:
        super().__init__('fake_bridge', context=context)
        self.publishing = False
        self.arm_q = np.array(KINOVA_HOME)
        self.mutate = None
        self.sent_stamps: list[int] = []
        self._pub_js = self.create_publisher(JointState, 'joint_states', RELIABLE)
        self._pub_odom = self.create_publisher(Odometry, 'odom', RELIABLE)
        self.create_timer(1.0 / rate, self._tick)

    def _tick(self):
        if not self.publishing:
            return
        stamp = self.get_clock().now().to_msg()
        js = JointState()
        js.header.stamp = stamp
        js.name = list(ALL_JOINTS)
        js.position = [0.0] * 8 + [float(v) for v in self.arm_q]
        js.velocity = [0.0] * 14
        js.effort = [0.0] * 14
        if self.mutate is not None:
            js = self.mutate(js)
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = 'odom'
        odom.child_frame_id = 'base_link'
        odom.pose.pose.orientation.w = 1.0
        self._pub_odom.publish(odom)
        self._pub_js.publish(js)
        self.sent_stamps.append(stamp.sec * 1_000_000_000 + stamp.nanosec)


class RosTestContext:
    """An rclpy context in the given ROS domain with nodes spun in a background thread.

    The thread runs rclpy's EventsExecutor (``spin_once`` in a loop): the
    Python SingleThreadedExecutor could not keep up with a 1 kHz-ish message
    load on a busy 2-core machine, so the test side lagged (the fake bridge
    paused, service answers came late) while the node under test was fine.
    """

    def __init__(self, domain: int) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.executor = EventsExecutor(context=self.context)
        self._nodes = []
        self._thread = None
        self._stop = False

    def add(self, node):
        """Add ``node`` to the executor and return it."""
        self.executor.add_node(node)
        self._nodes.append(node)
        return node

    def start(self):
        """Start spinning in a daemon thread."""
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            while not self._stop and self.context.ok():
                self.executor.spin_once(timeout_sec=0.05)
        except Exception:  # shutdown while spinning
            pass

    def close(self):
        """Stop spinning, destroy the nodes, shut the context down."""
        self._stop = True
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.executor.shutdown()
        for node in self._nodes:
            node.destroy_node()
        if self.context.ok():
            rclpy.shutdown(context=self.context)
