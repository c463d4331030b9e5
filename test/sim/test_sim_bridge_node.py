"""sim_bridge as a real process (real DDS in a private ROS domain) and a test client.

Realtime mode: the client receives joint_states, odom, ground truth and /clock
at the configured rates, drives the rover with commands, and sees the
watchdog stop it when the commands stop. Lockstep mode: the simulation steps
exactly when the three commands for the last state's stamp are in, and
otherwise waits for the lockstep timeout.
"""

import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import time

from nav_msgs.msg import Odometry
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from rover_wbc.names import ALL_JOINTS, ARM_JOINTS, DRIVE_JOINTS, STEER_JOINTS
from rover_wbc_msgs.msg import ArmTorqueCommand, Disturbance, SteeringCommand, WheelCommand

REPO = Path(__file__).resolve().parents[2]
QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
STARTUP_TIMEOUT = 30.0  # s of wall time for the node process to come up


def _node_command() -> list:
    exe = shutil.which('sim_bridge')
    if exe and os.environ.get('SIM_BRIDGE_USE_INSTALLED') == '1':
        return [exe]
    return [sys.executable, '-m', 'sim_bridge.node']


def _start(domain: int, params: dict, log_path: Path) -> subprocess.Popen:
    args = _node_command() + ['--ros-args']
    for k, v in params.items():
        args += ['-p', f'{k}:={v}']
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain)
    env['PYTHONPATH'] = str(REPO) + os.pathsep + env.get('PYTHONPATH', '')
    env['PYTHONUNBUFFERED'] = '1'
    log = open(log_path, 'w')  # noqa: SIM115 - closed by _stop
    proc = subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT, cwd=REPO)
    proc.log_file = log
    return proc


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)
    proc.log_file.close()


class Client(Node):
    """Test client: records what the bridge publishes and sends commands."""

    def __init__(self, context: Context) -> None:
        super().__init__('sim_bridge_test_client', context=context)
        self.joint_states, self.odom, self.truth, self.clock = [], [], [], []
        self.create_subscription(JointState, 'joint_states', self._on_joint_states, QOS)
        self.create_subscription(Odometry, 'odom', lambda m: self.odom.append(m), QOS)
        self.create_subscription(
            Odometry, 'ground_truth/odom', lambda m: self.truth.append(m), QOS
        )
        self.create_subscription(Clock, '/clock', lambda m: self.clock.append(m), QOS)
        self.pub_steering = self.create_publisher(SteeringCommand, 'steering_command', QOS)
        self.pub_wheel = self.create_publisher(WheelCommand, 'wheel_command', QOS)
        self.pub_arm = self.create_publisher(ArmTorqueCommand, 'arm_torque_command', QOS)
        self.pub_disturbance = self.create_publisher(Disturbance, 'disturbance', QOS)
        self.reset_client = self.create_client(Trigger, 'sim_bridge/reset')
        self.responder = None  # callable(JointState) run on each joint state

    def _on_joint_states(self, msg: JointState) -> None:
        self.joint_states.append(msg)
        if self.responder is not None:
            self.responder(msg)

    def send(self, stamp, wheel_rate: float = 0.0, channels=('steering', 'wheel', 'arm')):
        """Publish the commands (steering 0, wheel rate, arm torques 0) with a stamp."""
        if 'steering' in channels:
            m = SteeringCommand()
            m.header.stamp = stamp
            m.joint_names = list(STEER_JOINTS)
            m.position = [0.0] * 4
            self.pub_steering.publish(m)
        if 'wheel' in channels:
            m = WheelCommand()
            m.header.stamp = stamp
            m.mode = WheelCommand.MODE_VELOCITY
            m.joint_names = list(DRIVE_JOINTS)
            m.velocity = [wheel_rate] * 4
            self.pub_wheel.publish(m)
        if 'arm' in channels:
            m = ArmTorqueCommand()
            m.header.stamp = stamp
            m.joint_names = list(ARM_JOINTS)
            m.effort = list(self.arm_torques)
            self.pub_arm.publish(m)

    arm_torques = (0.0,) * 6


def _stamp_s(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


@pytest.fixture(scope='module')
def ros():
    domain = 100 + os.getpid() % 100
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    context = Context()
    rclpy.init(context=context)
    client = Client(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(client)

    def spin_until(predicate, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
            if predicate():
                return True
        return predicate()

    try:
        yield {'domain': domain, 'client': client, 'spin_until': spin_until}
    finally:
        executor.shutdown()
        client.destroy_node()
        rclpy.try_shutdown(context=context)


def _clear(client: Client) -> None:
    client.joint_states.clear()
    client.odom.clear()
    client.truth.clear()
    client.clock.clear()
    client.responder = None


@pytest.fixture()
def realtime_bridge(ros, tmp_path):
    params = {
        'time_mode': 'realtime',
        'state_rate': 200.0,
        'clock_rate': 100.0,
        'ground_truth_rate': 50.0,
        'watchdog.timeout': 0.25,
        'settle_time': 0.1,
    }
    proc = _start(ros['domain'], params, tmp_path / 'sim_bridge.log')
    try:
        yield proc, tmp_path / 'sim_bridge.log'
    finally:
        _stop(proc)
        _clear(ros['client'])


@pytest.fixture()
def lockstep_bridge(ros, tmp_path):
    params = {'time_mode': 'lockstep', 'lockstep.timeout': 1.0, 'settle_time': 0.1}
    proc = _start(ros['domain'], params, tmp_path / 'sim_bridge.log')
    try:
        yield proc, tmp_path / 'sim_bridge.log'
    finally:
        _stop(proc)
        _clear(ros['client'])


def test_realtime_rates_commands_and_watchdog(ros, realtime_bridge):
    proc, log_path = realtime_bridge
    client, spin_until = ros['client'], ros['spin_until']
    assert spin_until(lambda: len(client.joint_states) > 5 or proc.poll() is not None,
                      STARTUP_TIMEOUT), 'no joint_states from sim_bridge'
    assert proc.poll() is None, log_path.read_text()
    client.joint_states.clear()
    client.odom.clear()
    client.clock.clear()
    client.truth.clear()
    spin_until(lambda: False, 1.5)

    js = client.joint_states
    assert js and list(js[-1].name) == list(ALL_JOINTS)
    assert len(js[-1].position) == len(js[-1].velocity) == len(js[-1].effort) == 14

    def grid_and_rate(msgs, stamp_of, period):
        stamps = np.array([_stamp_s(stamp_of(m)) for m in msgs])
        assert np.all(np.diff(stamps) > 0), 'stamps not increasing'
        # Published on the configured grid of simulation time, never faster.
        k = stamps / period
        np.testing.assert_allclose(k, np.round(k), atol=1e-6)
        assert np.min(np.diff(stamps)) > period - 1e-9
        return (len(stamps) - 1) / (stamps[-1] - stamps[0])

    # The configured rates are upper bounds that an idle machine meets; a
    # loaded one merges publications (the realtime loop catches up several
    # periods per tick), so only a floor of 30 % is asserted here.
    for msgs, stamp_of, period in (
        (js, lambda m: m.header.stamp, 0.005),
        (client.odom, lambda m: m.header.stamp, 0.005),
        (client.clock, lambda m: m.clock, 0.01),
        (client.truth, lambda m: m.header.stamp, 0.02),
    ):
        assert len(msgs) > 3
        rate = grid_and_rate(msgs, stamp_of, period)
        assert 0.3 / period < rate <= 1.0 / period * 1.001
    odom = client.odom[-1]
    assert odom.header.frame_id == 'odom' and odom.child_frame_id == 'base_link'
    assert len(odom.pose.covariance) == 36
    # Simulation time advances with wall time (never faster than real time).
    assert 0.2 * 1.5 < _stamp_s(js[-1].header.stamp) - _stamp_s(js[0].header.stamp) < 1.5 * 1.1

    # Drive: commands at ~100 Hz wall -> the wheels turn at the commanded rate.
    def wheel_rates():
        return np.array(js[-1].velocity[4:8])

    t_sim0 = _stamp_s(js[-1].header.stamp)
    end = time.monotonic() + 10.0
    while time.monotonic() < end and _stamp_s(js[-1].header.stamp) < t_sim0 + 1.0:
        client.send(client.get_clock().now().to_msg(), wheel_rate=2.0)
        spin_until(lambda: False, 0.01)
    np.testing.assert_allclose(wheel_rates(), 2.0, atol=0.2)
    assert client.truth[-1].pose.pose.position.x > 0.05

    # The controller dies: the watchdog stops the drives (zero rate) and warns.
    assert spin_until(lambda: np.all(np.abs(wheel_rates()) < 0.05), 10.0), wheel_rates()
    x_stopped = client.truth[-1].pose.pose.position.x
    t_stopped = _stamp_s(client.truth[-1].header.stamp)
    assert spin_until(lambda: _stamp_s(client.truth[-1].header.stamp) > t_stopped + 0.3, 10.0)
    assert abs(client.truth[-1].pose.pose.position.x - x_stopped) < 0.005

    # Parameters through the standard parameter services (what `ros2 param` does).
    params = AsyncParameterClient(client, 'sim_bridge')
    assert params.wait_for_services(timeout_sec=5.0)
    future = params.set_parameters([Parameter('terrain.friction', value=0.5),
                                    Parameter('seed', value=3)])
    assert spin_until(future.done, 5.0)
    friction_ok, seed_ok = future.result().results
    assert friction_ok.successful and not seed_ok.successful  # seed is read-only
    future = params.get_parameters(['terrain.friction', 'terrain', 'time_mode'])
    assert spin_until(future.done, 5.0)
    values = [v.double_value or v.string_value for v in future.result().values]
    assert values == [0.5, 'rigid', 'realtime']

    # Disturbance and reset service.
    d = Disturbance()
    d.wrench.header.frame_id = 'base_link'
    d.wrench.wrench.force.x = 50.0
    d.duration.nanosec = 200_000_000
    client.pub_disturbance.publish(d)
    assert client.reset_client.wait_for_service(timeout_sec=5.0)
    future = client.reset_client.call_async(Trigger.Request())
    assert spin_until(future.done, 5.0)
    assert future.result().success
    n_truth = len(client.truth)
    assert spin_until(lambda: len(client.truth) > n_truth + 2, 5.0)
    assert abs(client.truth[-1].pose.pose.position.x) < 0.01  # back at the start

    _stop(proc)
    log = log_path.read_text()
    assert log.count('command watchdog tripped') >= 1, log
    assert 'disturbance on base_link' in log
    assert proc.returncode == 0, log


def test_lockstep_steps_exactly_when_commands_arrive(ros, lockstep_bridge):
    proc, log_path = lockstep_bridge
    client, spin_until = ros['client'], ros['spin_until']

    def respond(msg):
        client.send(msg.header.stamp, wheel_rate=1.0)

    client.responder = respond
    assert spin_until(lambda: len(client.joint_states) > 200 or proc.poll() is not None,
                      STARTUP_TIMEOUT + 5.0), 'lockstep did not run'
    assert proc.poll() is None, log_path.read_text()
    # Stop responding: the simulation waits (no new state before the timeout).
    client.responder = None
    spin_until(lambda: False, 0.1)
    n = len(client.joint_states)
    stamps = np.array([_stamp_s(m.header.stamp) for m in client.joint_states])
    steps = np.round(np.diff(stamps) / 0.001).astype(int)
    # While responding: exactly one control period per response, no gaps (the
    # first states may precede our subscription's match: skip them).
    assert np.all(steps[-150:] == 1), steps[-150:]
    clock_stamps = [_stamp_s(m.clock) for m in client.clock]
    assert clock_stamps[-1] == pytest.approx(stamps[-1], abs=1e-9)
    spin_until(lambda: False, 0.3)
    assert len(client.joint_states) == n  # waiting: 0.4 s < lockstep.timeout 1 s

    # Two of three commands do not step; the third does, at once.
    last = client.joint_states[-1]
    client.send(last.header.stamp, wheel_rate=1.0, channels=('steering', 'wheel'))
    spin_until(lambda: False, 0.1)
    assert len(client.joint_states) == n
    client.send(last.header.stamp, wheel_rate=1.0, channels=('arm',))
    assert spin_until(lambda: len(client.joint_states) == n + 1, 0.8)  # < lockstep.timeout
    assert _stamp_s(client.joint_states[-1].header.stamp) == pytest.approx(
        _stamp_s(last.header.stamp) + 0.001, abs=1e-9)

    # Without commands the timeout steps once per lockstep.timeout.
    t0 = time.monotonic()
    assert spin_until(lambda: len(client.joint_states) >= n + 3, 3.5)
    assert time.monotonic() - t0 > 1.5  # two timeouts of 1 s each
    assert len(client.joint_states) == n + 3
    _stop(proc)
    log = log_path.read_text()
    assert log.count('command watchdog tripped') >= 1, log
    assert proc.returncode == 0, log


def _flatten(tree: dict, prefix: str = '') -> dict:
    out = {}
    for k, v in tree.items():
        if isinstance(v, dict):
            out.update(_flatten(v, f'{prefix}{k}.'))
        else:
            out[f'{prefix}{k}'] = v
    return out


def test_parameter_file_matches_the_declared_defaults():
    """config/sim_bridge.yaml lists declared parameters with their default values."""
    import yaml

    from sim_bridge.node import SimBridgeNode

    data = yaml.safe_load((REPO / 'config' / 'sim_bridge.yaml').read_text())
    params = _flatten(data['sim_bridge']['ros__parameters'])
    context = Context()
    rclpy.init(context=context, domain_id=200 + os.getpid() % 30)
    try:
        node = SimBridgeNode(context=context)
        try:
            for name, value in params.items():
                assert node.has_parameter(name), name
                declared = node.get_parameter(name).value
                if isinstance(value, list):
                    np.testing.assert_allclose(declared, value, err_msg=name)
                else:
                    assert declared == value, name
                assert node.describe_parameter(name).description, name
            # Every parameter of the node is in the file (the terrain overrides
            # default to the preset and are listed as comments).
            internal = ('use_sim_time', 'start_type_description_service')
            missing = [n for n in node._parameters
                       if n not in params and n not in internal and not n.startswith('terrain.')]
            assert not missing, missing
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
