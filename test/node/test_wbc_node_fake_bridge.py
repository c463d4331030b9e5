"""wbc_node as a real process against a fake bridge in the test (real DDS, own domain).

The tests run in order on one node process: start-up without state, hold,
refused inputs and goals, parameter changes through the standard parameter
services, the services, the bridge dying, and the MCAP recording at the end.
Every command and state message received is checked for non-finite values.
"""

import time

from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
import numpy as np
import pytest
from rclpy.parameter import Parameter
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from wbc_node_helpers import (
    FakeBridge,
    Probe,
    RosTestContext,
    executable,
    log_text,
    start_process,
    stop_process,
    wait_for,
)

from rover_wbc.names import ALL_JOINTS, GENERALIZED_COORDS
from rover_wbc.nodes.message_conversion import matrix_from_pose, pose_from_matrix
from rover_wbc_msgs.msg import ControllerState, TaskTrajectory, TaskTrajectoryPoint
from rover_wbc_msgs.srv import SetPlatformMode

TIMEOUT = 0.5  # s, input timeouts of the node under test (load spikes here reach 0.25 s)
NODE_PARAMS = {
    'loop.rate': 250.0,
    'input.joint_states_timeout': TIMEOUT,
    'input.odom_timeout': TIMEOUT,
    'diagnostics.rate': 5.0,
    'platform_mode': 'torque',
}
HOLD = ControllerState.PHASE_HOLD
STOPPED = ControllerState.PHASE_STOPPED


@pytest.fixture(scope='module')
def system(ros_domain, tmp_path_factory):
    tmp = tmp_path_factory.mktemp('wbc_fake_bridge')
    params = dict(NODE_PARAMS, **{'recording.path': str(tmp / 'wbc.mcap')})
    proc = start_process(executable('wbc_node', 'rover_wbc.nodes.wbc_node'), params,
                         tmp / 'wbc_node.log', domain=ros_domain)
    ros = RosTestContext(ros_domain)
    probe = ros.add(Probe(ros.context))
    bridge = ros.add(FakeBridge(ros.context, rate=200.0))
    ros.start()
    system = {'proc': proc, 'probe': probe, 'bridge': bridge, 'tmp': tmp}
    try:
        yield system
    finally:
        ros.close()
        stop_process(proc)


def phase_is(probe, phase):
    state = probe.last_state()
    return state is not None and state.phase == phase


def fresh_states(probe, after: int, n: int = 5):
    """Wait for n controller_state messages after index ``after``; return them."""
    wait_for(lambda: len(probe.states) >= after + n, 5.0)
    with probe.lock:
        return probe.states[after:]


def test_no_command_before_state(system):
    probe, proc = system['probe'], system['proc']
    diag = wait_for(probe.last_diagnostics, 30.0)
    assert diag, f'no diagnostics from wbc_node; log:\n{log_text(proc)}'
    level, message, values = diag
    assert level == b'\x01' or level == 1, message  # WARN
    assert 'waiting' in message and values['phase'] == 'waiting'
    time.sleep(0.5)
    assert probe.count('steering') == probe.count('wheel') == probe.count('arm') == 0
    assert not probe.states


def test_holds_measured_pose_once_state_arrives(system):
    probe, bridge = system['probe'], system['bridge']
    bridge.publishing = True
    assert wait_for(lambda: probe.count('arm') >= 50, 10.0), log_text(system['proc'])
    assert wait_for(lambda: phase_is(probe, HOLD), 5.0)
    sent = set(bridge.sent_stamps)
    with probe.lock:
        arm = list(probe.commands['arm'])
        steering = list(probe.commands['steering'])
    for msg in arm[-20:] + steering[-20:]:
        assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec in sent
    state = probe.last_state()
    assert np.linalg.norm(state.task_error) < 1e-6
    assert state.cycles > 0 and state.period_p50 > 0.0
    # holding the arm up against gravity: non-zero torque on the shoulder/elbow
    assert max(abs(v) for v in arm[-1].effort[1:3]) > 0.5
    assert not probe.non_finite


def _mutate_for(bridge, mutate, n):
    count = {'n': 0}

    def f(js):
        count['n'] += 1
        if count['n'] <= n:
            return mutate(js)
        return js
    bridge.mutate = f
    assert wait_for(lambda: count['n'] > n + 5, 5.0)
    bridge.mutate = None


def _refused(probe, key):
    diag = probe.last_diagnostics()
    return int(diag[2][key]) if diag else 0


def test_nan_joint_states_refused(system):
    probe, bridge = system['probe'], system['bridge']
    before = _refused(probe, 'joint_states_refused')

    def nan(js):
        v = list(js.velocity)
        v[ALL_JOINTS.index('j2n6s300_joint_2')] = float('nan')
        js.velocity = v
        return js
    _mutate_for(bridge, nan, 5)
    assert wait_for(lambda: _refused(probe, 'joint_states_refused') >= before + 5, 3.0)
    assert 'non-finite entries' in log_text(system['proc'])
    assert phase_is(probe, HOLD)
    assert not probe.non_finite


def test_missing_joint_names_refused(system):
    probe, bridge = system['probe'], system['bridge']
    before = _refused(probe, 'joint_states_refused')

    def drop(js):
        keep = [i for i, n in enumerate(js.name) if n != 'steer_rl']
        js.name = [js.name[i] for i in keep]
        js.position = [js.position[i] for i in keep]
        js.velocity = [js.velocity[i] for i in keep]
        js.effort = [js.effort[i] for i in keep]
        return js
    _mutate_for(bridge, drop, 5)
    assert wait_for(lambda: _refused(probe, 'joint_states_refused') >= before + 5, 3.0)
    assert "missing joint(s) ['steer_rl']" in log_text(system['proc'])
    assert phase_is(probe, HOLD)
    assert not probe.non_finite


def _ee_pose(probe):
    state = probe.last_state()
    return matrix_from_pose(state.ee_pose)


def _task_goal(T_start, dx, times, frame='odom'):
    msg = TaskTrajectory()
    msg.header.frame_id = frame
    msg.hold_final = True
    for t, d in zip(times, dx):
        point = TaskTrajectoryPoint()
        point.time_from_start.sec = int(t)
        point.time_from_start.nanosec = int(round((t - int(t)) * 1e9))
        T = np.array(T_start)
        T[0, 3] += d
        pose_from_matrix(T, point.pose)
        msg.points.append(point)
    return msg


def _publish_goal(system, topic, cls, msg):
    probe = system['probe']
    n = len(probe.goal_status)
    pub = probe.create_publisher(cls, topic, 10)
    try:
        assert wait_for(lambda: pub.get_subscription_count() > 0, 5.0)
        pub.publish(msg)
        assert wait_for(lambda: len(probe.goal_status) > n, 5.0), f'no goal_status for {topic}'
    finally:
        probe.destroy_publisher(pub)
    return probe.goal_status[n]


def test_malformed_goals_refused(system):
    probe = system['probe']
    T = _ee_pose(probe)
    nan_goal = _task_goal(T, (0.0, 0.01), (0.0, 2.0))
    nan_goal.points[1].pose.position.z = float('nan')
    cases = [
        (_task_goal(T, (0.0, 0.01, 0.02), (0.0, 1.0, 1.0)), 'times not increasing'),
        (_task_goal(T, (0.0, 0.01), (0.0, 2.0), frame='map'), "unknown frame 'map'"),
        (nan_goal, 'non-finite'),
        (_task_goal(T, (0.0, 0.5), (0.0, 0.5)), 'exceeds v_max'),
    ]
    for msg, reason in cases:
        status = _publish_goal(system, 'task_trajectory', TaskTrajectory, msg)
        assert not status.accepted and reason in status.reason, status.reason
        assert status.source == 'task_trajectory'
    joint = JointTrajectory(joint_names=list(GENERALIZED_COORDS))
    joint.points.append(JointTrajectoryPoint(positions=[0.0] * 9))
    joint.points[0].time_from_start.sec = 1
    status = _publish_goal(system, 'joint_trajectory', JointTrajectory, joint)
    assert not status.accepted and 'control_mode joint' in status.reason
    pose = PoseStamped()
    pose.header.frame_id = 'odom'
    pose.pose.position.x = float('nan')
    pose.pose.orientation.w = 1.0
    status = _publish_goal(system, 'goal_pose', PoseStamped, pose)
    assert not status.accepted and 'non-finite' in status.reason
    time.sleep(0.2)
    assert phase_is(probe, HOLD)  # carries on holding
    assert not probe.non_finite


def test_parameter_change_takes_effect_and_invalid_refused(system):
    probe = system['probe']
    client = probe.params
    assert client.wait_for_services(timeout_sec=5.0)
    limit = 0.4
    result = probe.wait_future(client.set_parameters(
        [Parameter('limits.arm_torque_max', value=[limit] * 6)]))
    assert all(r.successful for r in result.results), result
    n = probe.count('arm')
    assert wait_for(lambda: probe.count('arm') > n + 20, 5.0)
    with probe.lock:
        newest = probe.commands['arm'][-10:]
    for msg in newest:
        assert max(abs(v) for v in msg.effort) <= limit + 1e-12
    got = probe.wait_future(client.get_parameters(['limits.arm_torque_max']))
    assert list(got.values[0].double_array_value) == [limit] * 6

    old = probe.wait_future(client.get_parameters(['task.k_trans'])).values[0]
    result = probe.wait_future(client.set_parameters(
        [Parameter('task.k_trans', value=[-1.0, 750.0, 750.0])]))
    assert not result.results[0].successful
    assert 'below the minimum' in result.results[0].reason
    result = probe.wait_future(client.set_parameters([Parameter('limits.v_ref_max', value=9.0)]))
    assert not result.results[0].successful and 'out of range' in result.results[0].reason
    now = probe.wait_future(client.get_parameters(['task.k_trans'])).values[0]
    assert list(now.double_array_value) == list(old.double_array_value)
    result = probe.wait_future(client.set_parameters(
        [Parameter('limits.arm_torque_max', value=[30.5, 30.5, 30.5, 6.8, 6.8, 6.8])]))
    assert result.results[0].successful
    assert not probe.non_finite


def test_platform_mode_switch_is_bumpless_service(system):
    probe = system['probe']
    response = probe.call(SetPlatformMode, 'set_platform_mode',
                          SetPlatformMode.Request(mode=SetPlatformMode.Request.MODE_VELOCITY))
    assert response.success, response.message
    n = probe.count('wheel')
    assert wait_for(lambda: probe.count('wheel') > n + 10, 5.0)
    with probe.lock:
        assert probe.commands['wheel'][-1].mode == 1
    got = probe.wait_future(probe.params.get_parameters(['platform_mode']))
    assert got.values[0].string_value == 'velocity'
    response = probe.call(SetPlatformMode, 'set_platform_mode',
                          SetPlatformMode.Request(mode=SetPlatformMode.Request.MODE_TORQUE))
    assert response.success, response.message


def test_hold_service_refuses_goals_until_resumed(system):
    probe = system['probe']
    assert probe.call(SetBool, 'hold', SetBool.Request(data=True)).success
    T = _ee_pose(probe)
    status = _publish_goal(system, 'task_trajectory', TaskTrajectory,
                           _task_goal(T, (0.0, 0.01), (0.0, 2.0)))
    assert not status.accepted and 'holding' in status.reason
    assert probe.call(SetBool, 'hold', SetBool.Request(data=False)).success


def test_emergency_stop_and_reset(system):
    probe = system['probe']
    response = probe.call(Trigger, 'emergency_stop', Trigger.Request())
    assert response.success
    assert wait_for(lambda: phase_is(probe, STOPPED), 3.0)
    assert wait_for(lambda: probe.last_diagnostics()[0] in (b'\x02', 2), 3.0)
    assert 'emergency_stop' in probe.last_diagnostics()[1]
    n = probe.count('wheel')
    assert wait_for(lambda: probe.count('wheel') > n + 5, 3.0)
    with probe.lock:
        wheel = probe.commands['wheel'][-1]
    assert all(v == 0.0 for v in list(wheel.torque) + list(wheel.velocity))
    response = probe.call(Trigger, 'reset_emergency_stop', Trigger.Request())
    assert response.success, response.message
    assert wait_for(lambda: phase_is(probe, HOLD), 3.0)
    assert wait_for(lambda: probe.last_diagnostics()[0] in (b'\x00', 0), 3.0)


def test_valid_goal_accepted(system):
    probe = system['probe']
    T = _ee_pose(probe)
    status = _publish_goal(system, 'task_trajectory', TaskTrajectory,
                           _task_goal(T, (0.0, 0.02), (0.0, 3.0)))
    assert status.accepted, status.reason
    assert wait_for(lambda: phase_is(probe, ControllerState.PHASE_TRACKING), 3.0)
    # a goal pose while tracking: accepted, blended from the moving reference
    T_goal = matrix_from_pose(probe.last_state().ee_pose_desired)
    T_goal[2, 3] += 0.01
    pose = PoseStamped()
    pose.header.frame_id = 'odom'
    pose_from_matrix(T_goal, pose.pose)
    status = _publish_goal(system, 'goal_pose', PoseStamped, pose)
    assert status.accepted, status.reason
    assert not probe.non_finite


def test_bridge_stopping_means_safe_stop_within_timeout(system):
    probe, bridge = system['probe'], system['bridge']
    t0 = time.monotonic()
    bridge.publishing = False
    assert wait_for(lambda: phase_is(probe, STOPPED), 5.0)
    elapsed = time.monotonic() - t0
    assert elapsed < TIMEOUT + 0.5, elapsed
    assert wait_for(lambda: probe.last_diagnostics()[0] in (b'\x02', 2), 3.0)
    level, message, values = probe.last_diagnostics()
    assert 'stale' in message and values['phase'] == 'stopped'
    assert not probe.non_finite


def test_recording_readable_after_shutdown(system):
    status = stop_process(system['proc'])
    assert status == 0, log_text(system['proc'])
    path = system['tmp'] / 'wbc.mcap'
    counts = {}
    with open(path, 'rb') as f:
        reader = make_reader(f)
        for schema, channel, _ in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
    for topic in ('joint_states', 'odom', 'arm_torque_command', 'controller_state',
                  'goal_status', 'task_trajectory', '/diagnostics'):
        assert counts.get(topic, 0) > 0, counts
