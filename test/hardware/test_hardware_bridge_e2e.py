"""End to end: wbc_node (a real process) drives the hardware bridge with emulated devices.

wbc_node runs as ``python -m rover_wbc.nodes.wbc_node --ros-args --params-file
config/hardware.yaml`` (the rover's configuration; only its input timeouts
and loop rate are relaxed for a loaded 2-core test machine) against the
hardware bridge in this process, on emulated EtherCAT slaves (netns) and
emulated CAN drives. For a few seconds it holds the rover, then follows a
``goal_pose``; throughout, no value outside the configured limits may reach
an emulated device and no bus may fault.
"""

from __future__ import annotations

import importlib.util
import math
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
KINOVA_HOME = tuple(math.radians(a) for a in (275.0, 167.5, 57.5, 241.0, 83.0, 75.0))
"""Jaco2 'home' pose (as sim_bridge starts the arm), rad."""
WBC_OVERRIDES = ('loop.rate:=250.0', 'input.joint_states_timeout:=0.25',
                 'input.odom_timeout:=0.25')


def _wbc_node_missing() -> str | None:
    try:
        if importlib.util.find_spec('rover_wbc.nodes.wbc_node') is None:
            return 'rover_wbc.nodes.wbc_node is not importable yet'
    except ImportError as exc:
        return f'rover_wbc.nodes.wbc_node is not importable yet: {exc}'
    if not (REPO / 'config' / 'hardware.yaml').is_file():
        return 'config/hardware.yaml (wbc_node on the rover) does not exist yet'
    return None


@pytest.fixture(scope='module')
def ros_domain(request):
    """Return a ROS domain id private to this module (from the pid and the module name)."""
    seed = sum(ord(c) for c in request.module.__name__)
    return 1 + (os.getpid() * 7 + seed) % 100


@pytest.fixture
def system(tmp_path, ros_domain):
    """Yield (rig, wbc_node process, its log, a model); both always stopped afterwards.

    wbc_node is started first and the rig once wbc_node is up, so that their
    start-up CPU bursts do not overlap on a 2-core machine.
    """
    from test_hardware_bridge_rig import BridgeRig, skip_reason, wait_for

    from rover_wbc.description import RobotDescription
    from rover_wbc.whole_body_model import WholeBodyModel

    reason = skip_reason() or _wbc_node_missing()
    if reason:
        pytest.skip(reason)
    # Built before anything runs: building it holds the GIL long enough to stall the bridge.
    model = WholeBodyModel(RobotDescription.default())
    log_path = tmp_path / 'wbc_node.log'
    log = open(log_path, 'wb')  # noqa: SIM115 - closed below
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain), PYTHONUNBUFFERED='1')
    args = [sys.executable, '-m', 'rover_wbc.nodes.wbc_node', '--ros-args',
            '--params-file', str(REPO / 'config' / 'hardware.yaml')]
    for override in WBC_OVERRIDES:
        args += ['-p', override]
    proc = subprocess.Popen(args, cwd=REPO, env=env, stdout=log, stderr=subprocess.STDOUT)
    rig = None
    try:
        up = wait_for(lambda: proc.poll() is not None or
                      'waiting for joint_states' in log_path.read_text(errors='replace'), 60.0)
        assert up and proc.poll() is None, log_path.read_text(errors='replace')[-3000:]
        # The rig's emulated CAN drives share this process's GIL with everything else:
        # heartbeat and feedback timeouts with a wide margin (fault detection is tested
        # in test_hardware_bridge_node.py).
        rig = BridgeRig(tmp_path, ros_domain, watchdog_timeout=0.25, arm_q0=KINOVA_HOME,
                        arm_timing={'heartbeat_timeout_s': 1.0,
                                    'drive_heartbeat_timeout_s': 1.2})
        yield rig, proc, log_path, model
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(10.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(5.0)
        log.close()
        if rig is not None:
            rig.close()


def test_wbc_node_drives_the_bridge_within_limits(system):
    from geometry_msgs.msg import PoseStamped
    from test_hardware_bridge_node import _check_limits
    from test_hardware_bridge_rig import wait_for

    from rover_wbc.nodes.message_conversion import pose_from_matrix
    from rover_wbc_msgs.msg import ControllerState

    rig, proc, log_path, model = system
    states = []
    lock = threading.Lock()

    def on_state(msg):
        with lock:
            states.append(msg)

    rig.client.create_subscription(ControllerState, 'controller_state', on_state, 10)

    def log_tail() -> str:
        return log_path.read_text(errors='replace')[-3000:]

    # The bridge sees fresh commands on all three channels (no bus fault meanwhile).
    assert wait_for(lambda: rig.node.watchdog.status.value == 'active' or proc.poll() is not None
                    or rig.backend.faults(), 20.0), 'no complete command set:\n' + log_tail()
    assert not rig.backend.faults(), rig.backend.faults()
    assert proc.poll() is None, log_tail()
    # Leaving the start-up safe stop needs no resume (the watchdog never tripped).
    assert rig.wait_running(5.0), log_tail()
    assert wait_for(lambda: any(s.phase == ControllerState.PHASE_HOLD for s in states), 10.0), \
        log_tail()
    applied = rig.node.applied_commands
    wait_for(lambda: False, 2.0)                      # hold for two seconds
    assert rig.node.applied_commands > applied + 100
    assert not rig.backend.faults(), rig.backend.faults()
    # A small end-effector motion: 5 cm up from where it is.
    js, odom = rig.client.joint_states, rig.client.odom
    o = odom.pose.pose.orientation
    theta = 2.0 * math.atan2(o.z, o.w)
    model.update([odom.pose.pose.position.x, odom.pose.pose.position.y, theta,
                  *js.position[8:14]], [0.0] * 9)
    T_odom_ee = model.T_odom_ee.copy()
    T_odom_ee[2, 3] += 0.05
    goal = PoseStamped()
    goal.header.frame_id = 'odom'
    goal.header.stamp = rig.client.get_clock().now().to_msg()
    pose_from_matrix(T_odom_ee, goal.pose)
    pub = rig.client.create_publisher(PoseStamped, 'goal_pose', 10)
    assert wait_for(lambda: pub.get_subscription_count() > 0, 5.0)
    pub.publish(goal)
    assert wait_for(lambda: any(s.phase == ControllerState.PHASE_TRACKING for s in states),
                    5.0), log_tail()
    wait_for(lambda: False, 2.0)
    assert proc.poll() is None, log_tail()
    assert not rig.backend.faults(), rig.backend.faults()
    assert rig.node.rejected_commands == 0
    _check_limits(rig)
