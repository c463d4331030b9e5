"""Closed loop: sim_bridge (MuJoCo, lockstep) and wbc_node as processes, real DDS.

wbc_node runs on /clock (use_sim_time from config/sim.yaml) with one control
cycle per joint state (loop.trigger state); the simulator steps only when it
has the three commands stamped with its latest state, so the run is the same
however loaded the machine is. The test sends a short end-effector
trajectory (3 cm forward and 1.5 cm left in 2 s, then regulation) and checks
the tracking and regulation errors that the node reports, the phases, the
stamps and the diagnostics; then it kills the simulator and expects the safe
stop within the input timeout.

Bounds (the controller's own task error x̃, from wheel odometry, rigid
ground): translational RMSE while tracking below 3 mm, maximum below 6 mm,
final error after 1 s of regulation below 2 mm and 0.01 rad. A run here gave
0.46 mm, 0.89 mm and 0.20 mm.
"""

import time

from builtin_interfaces.msg import Duration
import numpy as np
import pytest
from sensor_msgs.msg import JointState
from wbc_node_helpers import (
    RELIABLE,
    REPO,
    Probe,
    RosTestContext,
    executable,
    log_text,
    start_process,
    stop_process,
    wait_for,
)

from rover_wbc.nodes.message_conversion import matrix_from_pose, pose_from_matrix
from rover_wbc_msgs.msg import ControllerState, TaskTrajectory, TaskTrajectoryPoint

RMSE_MAX = 0.003  # m
ERROR_MAX = 0.006  # m
FINAL_MAX = 0.002  # m
FINAL_ROT_MAX = 0.01  # rad
TRAJECTORY = ((0.0, 0.0), (1.0, 0.015), (2.0, 0.03))  # (time s, forward offset m); left = half
REGULATION_TIME = 1.0  # s of simulated regulation before the final error is taken
INPUT_TIMEOUT = 1.0  # s, the node's input timeouts in this test


def sim_time(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


@pytest.fixture(scope='module')
def closed_loop(ros_domain, tmp_path_factory):
    tmp = tmp_path_factory.mktemp('wbc_lockstep')
    sim = start_process(
        executable('sim_bridge', 'sim_bridge.node'),
        {'time_mode': 'lockstep', 'lockstep.timeout': 0.3},
        tmp / 'sim_bridge.log', params_file=REPO / 'config' / 'sim_bridge.yaml', domain=ros_domain,
    )
    wbc = start_process(
        executable('wbc_node', 'rover_wbc.nodes.wbc_node'),
        {'loop.trigger': 'state', 'diagnostics.rate': 5.0,
         'input.joint_states_timeout': INPUT_TIMEOUT, 'input.odom_timeout': INPUT_TIMEOUT},
        tmp / 'wbc_node.log', params_file=REPO / 'config' / 'sim.yaml', domain=ros_domain,
    )
    ros = RosTestContext(ros_domain)
    probe = ros.add(Probe(ros.context))
    state_stamps = set()
    probe.create_subscription(
        JointState, 'joint_states',
        lambda m: state_stamps.add(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec),
        RELIABLE)
    ros.start()
    try:
        yield {'sim': sim, 'wbc': wbc, 'probe': probe, 'state_stamps': state_stamps}
    finally:
        ros.close()
        stop_process(wbc)
        stop_process(sim)


def test_tracks_task_trajectory_and_regulates(closed_loop):
    probe, wbc, sim = closed_loop['probe'], closed_loop['wbc'], closed_loop['sim']
    held = wait_for(lambda: probe.last_state() is not None
                    and probe.last_state().phase == ControllerState.PHASE_HOLD
                    and sim_time(probe.last_state()) > 0.1, 60.0)
    assert held, f'wbc_node log:\n{log_text(wbc)}\nsim_bridge log:\n{log_text(sim)}'
    T0 = matrix_from_pose(probe.last_state().ee_pose_desired)
    goal = TaskTrajectory(hold_final=True)
    goal.header.frame_id = 'odom'
    for t, dx in TRAJECTORY:
        point = TaskTrajectoryPoint(time_from_start=Duration(sec=int(t),
                                                             nanosec=int((t % 1.0) * 1e9)))
        T = T0.copy()
        T[0, 3] += dx
        T[1, 3] += dx / 2
        pose_from_matrix(T, point.pose)
        goal.points.append(point)
    pub = probe.create_publisher(TaskTrajectory, 'task_trajectory', 10)
    assert wait_for(lambda: pub.get_subscription_count() > 0, 10.0)
    first = len(probe.states)
    pub.publish(goal)
    assert wait_for(lambda: probe.goal_status, 10.0)
    status = probe.goal_status[-1]
    assert status.accepted, status.reason
    t_start = sim_time(probe.states[first])
    t_end = t_start + TRAJECTORY[-1][0] + REGULATION_TIME
    assert wait_for(lambda: sim_time(probe.last_state()) >= t_end, 120.0), log_text(wbc)

    with probe.lock:
        states = [s for s in probe.states[first:] if sim_time(s) <= t_end + 1e-9]
    tracking = [s for s in states if s.phase == ControllerState.PHASE_TRACKING]
    regulation = [s for s in states if s.phase == ControllerState.PHASE_REGULATION]
    assert len(tracking) > 1500 and len(regulation) > 500  # 1 kHz of simulated time
    assert sim_time(tracking[-1]) < sim_time(regulation[0])
    err = np.array([np.linalg.norm(s.task_error[:3]) for s in tracking])
    rmse = float(np.sqrt(np.mean(err ** 2)))
    final = regulation[-1]
    print(f'EE tracking RMSE {rmse * 1e3:.3f} mm, max {err.max() * 1e3:.3f} mm, final '
          f'{np.linalg.norm(final.task_error[:3]) * 1e3:.3f} mm / '
          f'{np.linalg.norm(final.task_error[3:]):.5f} rad; compute p50 '
          f'{final.compute_p50 * 1e6:.0f} us p99 {final.compute_p99 * 1e6:.0f} us')
    assert rmse < RMSE_MAX
    assert err.max() < ERROR_MAX
    assert np.linalg.norm(final.task_error[:3]) < FINAL_MAX
    assert np.linalg.norm(final.task_error[3:]) < FINAL_ROT_MAX
    # the desired pose ends at the goal
    T_des = matrix_from_pose(final.ee_pose_desired)
    np.testing.assert_allclose(T_des[:2, 3] - T0[:2, 3], (0.03, 0.015), atol=1e-6)
    # state message: timing figures filled, counters increasing
    assert final.cycles > len(states) and final.compute_p50 > 0.0 and final.period_p99 > 0.0
    # lockstep: every command acts on a state the simulator published
    with probe.lock:
        arm = list(probe.commands['arm'][-200:])
    stamps = closed_loop['state_stamps']
    assert all(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec in stamps
               for m in arm)
    level, message, values = probe.last_diagnostics()
    assert level in (b'\x00', 0), message
    assert values['phase'] == 'regulation' and values['loop_trigger'] == 'state'
    assert int(values['goals_accepted']) == 1
    assert not probe.non_finite


def test_killed_simulator_means_safe_stop_within_timeout(closed_loop):
    probe, sim = closed_loop['probe'], closed_loop['sim']
    t0 = time.monotonic()
    sim.kill()
    sim.wait(5.0)
    assert wait_for(lambda: probe.last_state().phase == ControllerState.PHASE_STOPPED, 10.0)
    assert time.monotonic() - t0 < INPUT_TIMEOUT + 0.5
    assert wait_for(lambda: probe.last_diagnostics()[0] in (b'\x02', 2), 3.0)
    level, message, values = probe.last_diagnostics()
    assert 'stale_joint_states' in message and values['phase'] == 'stopped'
    assert not probe.non_finite
