"""Benchmark of wbc_node's control loop against sim_bridge in real time (a script, not a test).

Starts ``sim_bridge`` (real time, config/sim_bridge.yaml) and ``wbc_node``
(config/sim.yaml, 1 kHz timer) as processes in a private ROS domain, lets
them run, and prints the loop figures wbc_node measures itself, read from
its /diagnostics (5 reports a second, each over the last 2000 cycles):
achieved rate (cycles counted over the run), period p50 (median of the
reports) / p99 (largest report) / max, compute time p50 / p99 (likewise),
and overruns (periods above 1.25 ms) counted over the run.

Usage::

    python -m rover_wbc.nodes.loop_benchmark [--duration 20] [--clock wall|sim] [-p NAME:=VALUE]

``--clock wall`` (default) paces the loop by the system clock, as on the
rover (stamp ages are then not checked: the simulator stamps with
simulation time); ``--clock sim`` runs the node on /clock (use_sim_time),
its timer following the simulator's clock. The last line is
``rate_hz=<f> period_p50_ms=<f> period_p99_ms=<f> period_max_ms=<f>
compute_p50_us=<f> compute_p99_us=<f> overruns=<n> cycles=<n>``.
Goal (issue 5): mean rate within 0.5 % of 1 kHz, period p99 at most 1.25 ms.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import shutil
import signal
import subprocess
import sys
import tempfile
import time

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor

from rover_wbc.config_files import config_path

REPO = Path(__file__).resolve().parents[2]


def _command(name: str, module: str) -> list[str]:
    installed = REPO / 'install' / 'rover_wbc' / 'lib' / 'rover_wbc' / name
    if installed.exists():
        return [str(installed)]
    found = shutil.which(name)
    return [found] if found else [sys.executable, '-m', module]


def _start(args: list[str], log: Path, env: dict) -> subprocess.Popen:
    out = open(log, 'wb')  # noqa: SIM115 - closed with the process
    proc = subprocess.Popen(args, stdout=out, stderr=subprocess.STDOUT, env=env)
    proc.log = out
    return proc


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5.0)
    proc.log.close()


def main(argv=None) -> int:
    """Run the benchmark; return 0 when figures were collected, 1 otherwise."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--duration', type=float, default=20.0, help='measured seconds')
    parser.add_argument('--warmup', type=float, default=3.0, help='seconds before measuring')
    parser.add_argument('--clock', choices=('wall', 'sim'), default='wall')
    parser.add_argument('--rate', type=float, default=1000.0, help='loop.rate, Hz')
    parser.add_argument('-p', '--param', action='append', default=[], metavar='NAME:=VALUE',
                        help='extra wbc_node parameter, e.g. controller_state.decimation:=10')
    args = parser.parse_args(argv)

    domain = 150 + os.getpid() % 80
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED='1')
    # the code of this checkout, also when the executables come from an older install
    env['PYTHONPATH'] = os.pathsep.join(
        [str(REPO)] + [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    logs = Path(tempfile.mkdtemp(prefix='wbc_loop_benchmark_'))
    node_params = ['-p', f'loop.rate:={args.rate}', '-p', 'loop.trigger:=timer',
                   '-p', 'loop.timer_clock:=ros', '-p', 'loop.timing_window:=2000',
                   '-p', 'diagnostics.rate:=5.0',
                   '-p', 'input.joint_states_timeout:=0.2', '-p', 'input.odom_timeout:=0.2']
    if args.clock == 'wall':
        node_params += ['-p', 'use_sim_time:=false', '-p', 'input.check_stamp_age:=false']
    for extra in args.param:
        node_params += ['-p', extra]
    sim = _start(_command('sim_bridge', 'sim_bridge.node')
                 + ['--ros-args', '--params-file', str(config_path('sim_bridge.yaml')),
                    '-p', 'time_mode:=realtime'], logs / 'sim_bridge.log', env)
    wbc = _start(_command('wbc_node', 'rover_wbc.nodes.wbc_node')
                 + ['--ros-args', '--params-file', str(config_path('sim.yaml'))] + node_params,
                 logs / 'wbc_node.log', env)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node('wbc_loop_benchmark', context=context)
    reports = []

    def on_diagnostics(msg):
        for status in msg.status:
            if status.name.startswith('wbc_node'):
                values = {kv.key: kv.value for kv in status.values}
                reports.append((time.monotonic(), status.message, values))

    node.create_subscription(DiagnosticArray, '/diagnostics', on_diagnostics, 10)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not (
            reports and reports[-1][2].get('phase') not in (None, 'waiting')
        ):
            executor.spin_once(timeout_sec=0.1)
        if not reports or reports[-1][2].get('phase') in (None, 'waiting'):
            print(f'wbc_node did not start; logs in {logs}', file=sys.stderr)
            return 1
        end_warmup = time.monotonic() + args.warmup
        while time.monotonic() < end_warmup:
            executor.spin_once(timeout_sec=0.1)
        first_index = len(reports) - 1
        end = time.monotonic() + args.duration
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
        _stop(wbc)
        _stop(sim)
    first, last = reports[first_index], reports[-1]
    measured = [r[2] for r in reports[first_index + 1:]]
    if not measured:
        print(f'no diagnostics during the run; logs in {logs}', file=sys.stderr)
        return 1

    def figure(key, how):
        return how(float(v[key]) for v in measured)

    cycles = int(last[2]['cycles']) - int(first[2]['cycles'])
    rate = cycles / (last[0] - first[0])
    overruns = int(last[2]['overruns']) - int(first[2]['overruns'])
    p50 = float(np.median([float(v['period_p50_ms']) for v in measured]))
    p99 = figure('period_p99_ms', max)
    p_max = figure('period_max_ms', max)
    c50 = float(np.median([float(v['compute_p50_ms']) for v in measured])) * 1e3
    c99 = figure('compute_p99_ms', max) * 1e3
    print(f'wbc_node against sim_bridge (realtime), clock {args.clock}, {args.duration:g} s, '
          f'{len(measured)} reports; logs in {logs}')
    print(f'last status: {last[1]}')
    print(f'achieved rate {rate:.1f} Hz ({100.0 * (rate - args.rate) / args.rate:+.2f} %), '
          f'period p50/p99/max {p50:.3f}/{p99:.3f}/{p_max:.3f} ms, compute p50/p99 '
          f'{c50:.0f}/{c99:.0f} us, overruns {overruns} of {cycles}')
    print(f'rate_hz={rate:.2f} period_p50_ms={p50:.3f} period_p99_ms={p99:.3f} '
          f'period_max_ms={p_max:.3f} compute_p50_us={c50:.1f} compute_p99_us={c99:.1f} '
          f'overruns={overruns} cycles={cycles}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
