"""wbc_node in joint control mode against the fake bridge: joint trajectory goals.

The node runs with ``control_mode: joint`` (read-only, set at start-up); a
JointTrajectory over the 9 coordinates (platform x, y, θ named as joints)
is accepted and tracked, malformed ones are refused with their reason, task
goals are refused in this mode, and nothing non-finite is published.
"""

import numpy as np
import pytest
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from wbc_node_helpers import (
    KINOVA_HOME,
    FakeBridge,
    Probe,
    RosTestContext,
    executable,
    log_text,
    start_process,
    stop_process,
    wait_for,
)

from rover_wbc.names import GENERALIZED_COORDS
from rover_wbc_msgs.msg import ControllerState, TaskTrajectory, TaskTrajectoryPoint


@pytest.fixture(scope='module')
def system(ros_domain, tmp_path_factory):
    tmp = tmp_path_factory.mktemp('wbc_joint_mode')
    proc = start_process(
        executable('wbc_node', 'rover_wbc.nodes.wbc_node'),
        {'control_mode': 'joint', 'loop.rate': 250.0, 'input.joint_states_timeout': 0.5,
         'input.odom_timeout': 0.5, 'diagnostics.rate': 5.0},
        tmp / 'wbc_node.log', domain=ros_domain)
    ros = RosTestContext(ros_domain)
    probe = ros.add(Probe(ros.context))
    bridge = ros.add(FakeBridge(ros.context, rate=200.0))
    ros.start()
    bridge.publishing = True
    try:
        yield {'proc': proc, 'probe': probe}
    finally:
        ros.close()
        stop_process(proc)


def joint_goal(names=GENERALIZED_COORDS, offsets=None, times=(1.0, 2.0)):
    q_home = dict(zip(GENERALIZED_COORDS, (0.0, 0.0, 0.0) + KINOVA_HOME))
    offsets = offsets or {'j2n6s300_joint_1': 0.05, 'platform_x': 0.02}
    msg = JointTrajectory(joint_names=list(names))
    for k, t in enumerate(times):
        scale = (k + 1) / len(times)
        point = JointTrajectoryPoint(
            positions=[q_home.get(n, 0.0) + scale * offsets.get(n, 0.0) for n in names])
        point.time_from_start.sec = int(t)
        point.time_from_start.nanosec = int(round((t % 1.0) * 1e9))
        msg.points.append(point)
    return msg


def publish(probe, topic, cls, msg):
    n = len(probe.goal_status)
    pub = probe.create_publisher(cls, topic, 10)
    try:
        assert wait_for(lambda: pub.get_subscription_count() > 0, 5.0)
        pub.publish(msg)
        assert wait_for(lambda: len(probe.goal_status) > n, 5.0)
    finally:
        probe.destroy_publisher(pub)
    return probe.goal_status[n]


def test_joint_mode_holds_then_refuses_bad_goals(system):
    probe = system['probe']
    assert wait_for(lambda: probe.last_state() is not None
                    and probe.last_state().phase == ControllerState.PHASE_HOLD, 30.0), \
        log_text(system['proc'])
    assert probe.last_state().control_mode == ControllerState.CONTROL_JOINT
    assert np.abs(probe.last_state().joint_error).max() < 1e-9
    bad_names = joint_goal(names=GENERALIZED_COORDS[:-1] + ('steer_fl',))
    status = publish(probe, 'joint_trajectory', JointTrajectory, bad_names)
    assert not status.accepted and "missing ['j2n6s300_joint_6']" in status.reason
    too_fast = joint_goal(offsets={'platform_x': 2.0}, times=(1.0, 2.0))
    status = publish(probe, 'joint_trajectory', JointTrajectory, too_fast)
    assert not status.accepted and 'platform speed' in status.reason
    nan = joint_goal()
    nan.points[0].positions = [float('nan')] + list(nan.points[0].positions[1:])
    status = publish(probe, 'joint_trajectory', JointTrajectory, nan)
    assert not status.accepted and 'platform_x' in status.reason
    task = TaskTrajectory(points=[TaskTrajectoryPoint()])
    task.header.frame_id = 'odom'
    task.points[0].pose.orientation.w = 1.0
    status = publish(probe, 'task_trajectory', TaskTrajectory, task)
    assert not status.accepted and 'needs control_mode task' in status.reason
    assert probe.last_state().phase == ControllerState.PHASE_HOLD
    assert not probe.non_finite


def test_joint_trajectory_accepted_and_tracked(system):
    probe = system['probe']
    status = publish(probe, 'joint_trajectory', JointTrajectory, joint_goal())
    assert status.accepted, status.reason
    assert wait_for(lambda: probe.last_state().phase == ControllerState.PHASE_TRACKING, 3.0)
    assert not probe.non_finite
