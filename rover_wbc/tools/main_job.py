"""The main job: the simulated rover tracks a whole-body trajectory, end to end over ROS.

::

    python -m rover_wbc.tools.main_job [--trajectory FILE] [--out DIR]

It starts the installed executables ``sim_bridge`` (MuJoCo rover, lockstep
time) and ``wbc_node`` (the controller, on simulated time, one cycle per
simulated state), then ``goal_sender`` with a task trajectory file
(default: ``config/trajectories/main_job.yaml``: Cartesian end-effector
tracking that ends in regulation). While the robot moves it records, over
DDS, the controller state, the ground-truth platform pose and the joint
states. At the end it prints the end-effector tracking errors (against
ground truth, and as the controller sees them from wheel odometry) and the
loop timing, and writes ``metrics.json`` and ``main_job.png`` to the output
folder. Every number printed comes from this run.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

from ament_index_python.packages import get_package_prefix, get_package_share_directory
from nav_msgs.msg import Odometry
import numpy as np
import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from rover_wbc.description import RobotDescription
from rover_wbc.names import ARM_JOINTS
from rover_wbc.nodes.message_conversion import (
    matrix_from_pose,
    stamp_to_seconds,
    yaw_from_quaternion,
)
from rover_wbc.trajectories.so3 import log3
from rover_wbc.whole_body_model import WholeBodyModel
from rover_wbc_msgs.msg import ControllerState

PHASE_NAMES = {ControllerState.PHASE_TRACKING: 'tracking',
               ControllerState.PHASE_REGULATION: 'regulation',
               ControllerState.PHASE_HOLD: 'hold',
               ControllerState.PHASE_STOPPED: 'stopped'}


class Recorder(Node):
    """Record controller state, ground truth and joint states by their stamps."""

    def __init__(self) -> None:
        super().__init__('main_job_recorder')
        self.states = []
        self.truth = {}
        self.arm = {}
        self.last_stamp = 0.0
        self.create_subscription(ControllerState, 'controller_state', self._on_state, 1000)
        self.create_subscription(Odometry, 'ground_truth/odom', self._on_truth, 1000)
        self.create_subscription(JointState, 'joint_states', self._on_joints, 1000)

    def _on_state(self, msg: ControllerState) -> None:
        self.states.append(msg)
        self.last_stamp = max(self.last_stamp, stamp_to_seconds(msg.header.stamp))

    def _on_truth(self, msg: Odometry) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        self.truth[round(stamp_to_seconds(msg.header.stamp), 6)] = (
            p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w))

    def _on_joints(self, msg: JointState) -> None:
        pos = dict(zip(msg.name, msg.position))
        if all(j in pos for j in ARM_JOINTS):
            self.arm[round(stamp_to_seconds(msg.header.stamp), 6)] = [pos[j] for j in ARM_JOINTS]


def pose_error(T: np.ndarray, T_des: np.ndarray) -> tuple[float, float]:
    """Return (translational m, rotational rad) error between two poses."""
    return (float(np.linalg.norm(T[:3, 3] - T_des[:3, 3])),
            float(np.linalg.norm(log3(T[:3, :3] @ T_des[:3, :3].T))))


def _nearest(samples: dict, t: float, steps: int = 2, step: float = 1e-3):
    """Return the sample stamped t, or the nearest within ``steps`` control periods, or None."""
    for k in range(steps + 1):
        for key in (round(t - k * step, 6), round(t + k * step, 6)):
            if key in samples:
                return samples[key]
    return None


def _stats(errors: list) -> dict | None:
    """Return RMSE and maximum of (translational, rotational) error pairs."""
    e = np.array(errors)
    if e.size == 0:
        return None
    return {'rmse_trans_m': float(np.sqrt(np.mean(e[:, 0] ** 2))),
            'rmse_rot_rad': float(np.sqrt(np.mean(e[:, 1] ** 2))),
            'max_trans_m': float(e[:, 0].max()), 'max_rot_rad': float(e[:, 1].max())}


def evaluate(rec: Recorder, goal_time: float) -> dict:
    """Compute the series and metrics from a recording.

    The controller's own view (end-effector pose from wheel odometry and the
    measured arm joints) comes with every controller_state; the ground truth
    (true platform pose from the simulator with the measured arm joints) at
    the rate of ground_truth/odom, matched to the controller_state of the same stamp.
    """
    model = WholeBodyModel(RobotDescription.default())
    rows = []
    for msg in rec.states:
        t = stamp_to_seconds(msg.header.stamp)
        if t < goal_time:
            continue
        T_des = matrix_from_pose(msg.ee_pose_desired)
        T_odom = matrix_from_pose(msg.ee_pose)
        row = {'t': t, 'phase': PHASE_NAMES.get(msg.phase, str(msg.phase)),
               'p_des': T_des[:3, 3].tolist(), 'p_odom': T_odom[:3, 3].tolist(),
               'e_odom': pose_error(T_odom, T_des)}
        truth = rec.truth.get(round(t, 6))
        arm = _nearest(rec.arm, t) if truth is not None else None
        if arm is not None:
            model.update(np.concatenate((truth, arm)), np.zeros(9))
            T_true = np.array(model.T_odom_ee)
            row['p_true'] = T_true[:3, 3].tolist()
            row['e_true'] = pose_error(T_true, T_des)
        rows.append(row)
    if not rows:
        raise RuntimeError('no controller_state was recorded after the goal was sent')
    last = rec.states[-1]
    tracking = [r for r in rows if r['phase'] == 'tracking']
    with_truth = [r for r in rows if 'e_true' in r]
    final = with_truth[-1] if with_truth else rows[-1]
    final_error = final.get('e_true', final['e_odom'])
    durations = {}
    for a, b in zip(rows, rows[1:]):
        durations[a['phase']] = durations.get(a['phase'], 0.0) + (b['t'] - a['t'])
    metrics = {
        'ground_truth': _stats([r['e_true'] for r in tracking if 'e_true' in r]),
        'odometry': _stats([r['e_odom'] for r in tracking]),
        'final_trans_m': final_error[0],
        'final_rot_rad': final_error[1],
        'final_phase': rows[-1]['phase'],
        'phase_durations_s': durations,
        'loop': {'period_p50_s': last.period_p50, 'period_p99_s': last.period_p99,
                 'period_max_s': last.period_max, 'compute_p50_s': last.compute_p50,
                 'compute_p99_s': last.compute_p99, 'overruns': int(last.overruns),
                 'cycles': int(last.cycles)},
        'samples': len(rows),
        'ground_truth_samples': len(with_truth),
    }
    return {'metrics': metrics, 'rows': rows}


def plot(rows: list, path: pathlib.Path) -> None:
    """Write the reference, actual and error plot."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t0 = rows[0]['t']
    t = np.array([r['t'] for r in rows]) - t0
    p_des = np.array([r['p_des'] for r in rows])
    e_odom = np.array([r['e_odom'] for r in rows])
    truth = [r for r in rows if 'p_true' in r]
    have_true = bool(truth)
    act = truth if have_true else rows
    t_act = np.array([r['t'] for r in act]) - t0
    p_act = np.array([r['p_true' if have_true else 'p_odom'] for r in act])
    e = np.array([r['e_true' if have_true else 'e_odom'] for r in act])
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    for k, name in enumerate('xyz'):
        axes[0].plot(t, p_des[:, k], '--', color=f'C{k}', label=f'{name} reference')
        axes[0].plot(t_act, p_act[:, k], '-', color=f'C{k}', label=f'{name} actual')
    axes[0].set_ylabel('end effector in odom [m]')
    axes[0].legend(ncol=3, fontsize=8)
    src = 'ground truth' if have_true else 'odometry'
    axes[1].plot(t_act, 100 * e[:, 0], label=f'translational ({src})')
    axes[1].plot(t, 100 * e_odom[:, 0], ':', label='translational (as controller sees it)')
    axes[1].set_ylabel('error [cm]')
    axes[1].legend(fontsize=8)
    axes[2].plot(t_act, np.degrees(e[:, 1]), color='C2', label=f'rotational ({src})')
    axes[2].set_ylabel('error [deg]')
    axes[2].set_xlabel('time since goal [s]')
    axes[2].legend(fontsize=8)
    reg = [r['t'] - rows[0]['t'] for r in rows if r['phase'] == 'regulation']
    if reg:
        for ax in axes:
            ax.axvspan(reg[0], reg[-1], color='0.9', zorder=0)
        axes[2].text(reg[0], axes[2].get_ylim()[1] * 0.9, ' regulation', fontsize=8)
    fig.suptitle('rover_wbc main job: whole-body end-effector tracking (MuJoCo, lockstep)')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def start(cmd: list, log_path: pathlib.Path, env: dict) -> subprocess.Popen:
    """Start an executable with its output in a log file."""
    log = open(log_path, 'w', encoding='utf-8')  # noqa: SIM115 - closed with the process
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                            start_new_session=True)


def stop(proc: subprocess.Popen) -> None:
    """Stop a process with SIGINT, then SIGKILL."""
    if proc.poll() is not None:
        return
    os.killpg(proc.pid, signal.SIGINT)
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def main(argv=None) -> int:
    """Run the main job; return the exit status."""
    share = pathlib.Path(get_package_share_directory('rover_wbc'))
    lib = pathlib.Path(get_package_prefix('rover_wbc')) / 'lib' / 'rover_wbc'
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--trajectory', default=str(share / 'config' / 'trajectories'
                                                    / 'main_job.yaml'))
    parser.add_argument('--out', default='out/main_job')
    parser.add_argument('--terrain', default='rigid')
    parser.add_argument('--platform-mode', default='velocity', choices=('torque', 'velocity'))
    parser.add_argument('--settle', type=float, default=6.0,
                        help='seconds of regulation recorded after the trajectory ends')
    parser.add_argument('--timeout', type=float, default=170.0, help='wall-clock limit, s')
    args = parser.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 100 + 1))
    os.environ['ROS_DOMAIN_ID'] = env['ROS_DOMAIN_ID']

    procs = []
    wall0 = time.monotonic()
    rclpy.init()
    rec = Recorder()
    status = 1
    try:
        procs.append(start([str(lib / 'sim_bridge'), '--ros-args', '--params-file',
                            str(share / 'config' / 'sim_bridge.yaml'),
                            '-p', 'time_mode:=lockstep', '-p', f'terrain:={args.terrain}'],
                           out / 'sim_bridge.log', env))
        procs.append(start([str(lib / 'wbc_node'), '--ros-args', '--params-file',
                            str(share / 'config' / 'sim.yaml'), '-p', 'use_sim_time:=true',
                            '-p', 'loop.trigger:=state',
                            '-p', f'platform_mode:={args.platform_mode}'],
                           out / 'wbc_node.log', env))
        sender = start([str(lib / 'goal_sender'), '--trajectory', args.trajectory,
                        '--timeout', '60'], out / 'goal_sender.log', env)
        procs.append(sender)
        print(f'[main_job] sim_bridge + wbc_node started (ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}),'
              f' sending {args.trajectory}', flush=True)
        while sender.poll() is None and time.monotonic() - wall0 < args.timeout:
            rclpy.spin_once(rec, timeout_sec=0.05)
        if sender.returncode != 0:
            print(f'[main_job] the goal was not accepted (goal_sender exit {sender.returncode});'
                  f' see {out}/*.log', file=sys.stderr)
            return 1
        goal_time = rec.last_stamp
        tracking_seen = False
        end_time = None
        while time.monotonic() - wall0 < args.timeout:
            rclpy.spin_once(rec, timeout_sec=0.05)
            phases = {s.phase for s in rec.states[-50:]}
            tracking_seen |= ControllerState.PHASE_TRACKING in phases
            if any(p.poll() is not None for p in procs[:2]):
                print('[main_job] a node exited early; see the logs in ' + str(out),
                      file=sys.stderr)
                return 1
            done = [s for s in rec.states[-50:] if s.phase != ControllerState.PHASE_TRACKING]
            if tracking_seen and done and end_time is None:
                end_time = stamp_to_seconds(done[0].header.stamp)
            if end_time is not None and rec.last_stamp >= end_time + args.settle:
                break
        else:
            print('[main_job] wall-clock limit reached before the trajectory ended',
                  file=sys.stderr)
            return 1
        wall = time.monotonic() - wall0
        result = evaluate(rec, goal_time)
        m = result['metrics']
        m['wall_time_s'] = wall
        m['sim_time_s'] = rec.last_stamp - goal_time
        m.update({'trajectory': args.trajectory, 'terrain': args.terrain,
                  'platform_mode': args.platform_mode, 'time_mode': 'lockstep'})
        (out / 'metrics.json').write_text(json.dumps(m, indent=2))
        plot(result['rows'], out / 'main_job.png')
        gt, od, loop = m['ground_truth'], m['odometry'], m['loop']
        print('\nrover_wbc main job: end-effector tracking (MuJoCo rover, lockstep, '
              f'{args.terrain} terrain, platform {args.platform_mode} mode)')
        if gt:
            print(f'  ground truth   RMSE {100 * gt["rmse_trans_m"]:6.2f} cm '
                  f'{math.degrees(gt["rmse_rot_rad"]):6.2f} deg   max '
                  f'{100 * gt["max_trans_m"]:6.2f} cm {math.degrees(gt["max_rot_rad"]):6.2f} deg')
        if od:
            print(f'  odometry view  RMSE {100 * od["rmse_trans_m"]:6.2f} cm '
                  f'{math.degrees(od["rmse_rot_rad"]):6.2f} deg   max '
                  f'{100 * od["max_trans_m"]:6.2f} cm {math.degrees(od["max_rot_rad"]):6.2f} deg')
        print(f'  after {args.settle:.1f} s of regulation: {100 * m["final_trans_m"]:.2f} cm, '
              f'{math.degrees(m["final_rot_rad"]):.2f} deg (phase {m["final_phase"]})')
        print(f'  controller cycle compute p50 {1e6 * loop["compute_p50_s"]:.0f} us, p99 '
              f'{1e6 * loop["compute_p99_s"]:.0f} us; cycles over the 1 ms budget '
              f'{loop["overruns"]} of {loop["cycles"]}')
        print(f'  lockstep step period (wall clock) p50 {1e3 * loop["period_p50_s"]:.2f} ms, '
              f'p99 {1e3 * loop["period_p99_s"]:.2f} ms')
        print(f'  {m["sim_time_s"]:.1f} s simulated in {wall:.1f} s wall clock')
        print(f'  metrics: {out / "metrics.json"}\n  plot:    {out / "main_job.png"}')
        status = 0
    finally:
        for p in reversed(procs):
            stop(p)
        rec.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
