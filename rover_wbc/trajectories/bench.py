"""Benchmark of trajectory sampling (a script, not a test).

Run ``python -m rover_wbc.trajectories.bench [--samples N]``. Prints the cost of
one ``sample(t)`` call (mean, p50, p99 in microseconds) for the trajectory
kinds the controller samples once per 1 kHz cycle, and the cost of
constructing and limit-checking a long trajectory (what a goal callback pays).
The last line is ``task_sample_p50_us=<f> task_sample_p99_us=<f>
joint_sample_p50_us=<f> check_limits_ms=<f>``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from rover_wbc.trajectories.joint_trajectory import JointTrajectory
from rover_wbc.trajectories.minimum_jerk import minimum_jerk_task
from rover_wbc.trajectories.paper_trajectories import exp1_platform_sinusoid, exp2_cartesian
from rover_wbc.trajectories.so3 import exp3, make_pose
from rover_wbc.trajectories.task_trajectory import TaskTrajectory


def _time_samples(traj, n: int) -> np.ndarray:
    ts = np.linspace(traj.start_time, traj.end_time, n)
    out = np.empty(n)
    clock = time.perf_counter_ns
    for i, t in enumerate(ts.tolist()):
        t0 = clock()
        traj.sample(t)
        out[i] = clock() - t0
    return out * 1e-3


def _row(name: str, us: np.ndarray) -> tuple[float, float]:
    p50, p99 = np.percentile(us, (50, 99))
    print(f'{name:38s} mean {us.mean():7.2f} us  p50 {p50:7.2f} us  p99 {p99:7.2f} us')
    return float(p50), float(p99)


def main(argv=None) -> None:
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--samples', type=int, default=20000, help='samples per trajectory')
    args = parser.parse_args(argv)
    n = max(100, args.samples)
    rng = np.random.default_rng(0)
    T0 = make_pose(exp3((0.0, 3.0, 0.2)), (0.6, 0.0, 0.5))
    times = np.cumsum(rng.uniform(0.5, 1.5, 20))
    poses = [make_pose(exp3(rng.normal(size=3) * 0.5), rng.normal(size=3)) for _ in times]
    kinds = {
        'task: cubic, 20 waypoints': TaskTrajectory(times, poses),
        'task: cubic + q_y, 20 waypoints': TaskTrajectory(
            times, poses, q_y=rng.normal(size=(len(times), 3))
        ),
        'task: minimum jerk + q_y': minimum_jerk_task(
            T0, make_pose(np.eye(3), (1, 0, 0)), 5.0, q_y_start=(0, 0, 0)
        ),
        'task: exp2 (216 knots, q_y)': exp2_cartesian(T0, q_y_start=(0.0, 0.0, 0.0)),
        'joint: cubic, 20 waypoints': JointTrajectory(times, rng.normal(size=(len(times), 9))),
        'joint: exp1 (821 knots)': exp1_platform_sinusoid(np.zeros(9)),
    }
    task_p50 = task_p99 = joint_p50 = 0.0
    for name, traj in kinds.items():
        _time_samples(traj, 200)  # warm-up
        p50, p99 = _row(name, _time_samples(traj, n))
        if name.startswith('task: exp2'):
            task_p50, task_p99 = p50, p99
        if name.startswith('joint: exp1'):
            joint_p50 = p50
    t0 = time.perf_counter()
    traj = exp2_cartesian(T0, q_y_start=(0.0, 0.0, 0.0))
    t1 = time.perf_counter()
    traj.check_limits(0.5, 1.0)
    t2 = time.perf_counter()
    print(f'exp2_cartesian construction {1e3 * (t1 - t0):.2f} ms, '
          f'check_limits (43 s at 10 ms) {1e3 * (t2 - t1):.2f} ms')
    print(f'task_sample_p50_us={task_p50:.2f} task_sample_p99_us={task_p99:.2f} '
          f'joint_sample_p50_us={joint_p50:.2f} check_limits_ms={1e3 * (t2 - t1):.2f}')


if __name__ == '__main__':
    main()
