"""Benchmark: simulation speed of the full rover model as a real-time factor.

Run ``python -m sim_bridge.bench`` (``--quick`` for shorter runs, ``--no-node``
to skip the ROS part). Prints, for the plant alone (ROS-free):

* physics and actuator models only (wheel odometry off),
* the default plant (wheel odometry at 1 kHz, as on the rover),
* the default plant plus a ``robot_state()`` read every period (what a
  controller in the same process does),
* on soil (rolling resistance and grousers),

with bare ``mj_step`` calls on the same model as a reference (the ceiling;
the script also prints each plant row's Python overhead per control period
over those bare calls),

and, inside the sim_bridge node (a separate process; real DDS in a private
ROS domain):

* free-running: realtime mode with ``real_time_factor`` 100 (as fast as it goes),
* lockstep with a trivial responder that answers every joint state with
  the three commands at once.

Real-time factor = simulated seconds / wall seconds; for the plant rows also
simulated seconds / CPU seconds of this process (what one otherwise idle
core would give: less sensitive to other load on a shared machine). Goal: at
least 20 for the plant alone. Wall figures depend on the machine's load: the
script also prints the load average.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import subprocess
import sys
import time

import numpy as np

from sim_bridge.plant_config import PlantConfig
from sim_bridge.rover_plant import RoverPlant
from sim_bridge.terrain import SOIL

GOAL_RTF = 20.0
"""Goal real-time factor of the plant alone."""


def _drive_command(plant: RoverPlant) -> None:
    kin = plant.kinematics
    sol = kin.steering_angles(0.3, 0.5)
    plant.set_steering(sol.angles)
    plant.set_drive_rates(kin.wheel_rates(0.2, sol))
    plant.set_arm_torques(np.zeros(6))


def plant_rtf(config: PlantConfig, seconds: float, read_state: bool = False) -> tuple:
    """Real-time factors (wall clock, CPU time) of a plant driving a curve for ``seconds``."""
    plant = RoverPlant(config=config)
    _drive_command(plant)
    plant.step(200)
    n = int(round(seconds / plant.control_period))
    t0, c0 = time.perf_counter(), time.process_time()
    if read_state:
        for _ in range(n):
            plant.step()
            plant.robot_state()
    else:
        plant.step(n)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim = n * plant.control_period
    return sim / wall, sim / cpu


def mujoco_rtf(seconds: float) -> tuple:
    """Real-time factors (wall, CPU) of bare ``mj_step`` calls on the rover model."""
    import mujoco

    plant = RoverPlant()
    _drive_command(plant)
    plant.step(200)
    m, d = plant.model, plant.data
    n = int(round(seconds / m.opt.timestep))
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        mujoco.mj_step(m, d)
    sim = n * m.opt.timestep
    return sim / (time.perf_counter() - t0), sim / (time.process_time() - c0)


def node_rtf(mode: str, seconds: float) -> float:
    """Real-time factor of the sim_bridge node process, measured on its /clock."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from rover_wbc.names import ARM_JOINTS, DRIVE_JOINTS, STEER_JOINTS
    from rover_wbc_msgs.msg import ArmTorqueCommand, SteeringCommand, WheelCommand

    domain = 150 + os.getpid() % 80
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED='1')
    repo = str(Path(__file__).resolve().parents[1])
    env['PYTHONPATH'] = repo + os.pathsep + env.get('PYTHONPATH', '')
    params = ['-p', 'settle_time:=0.1', '-p', 'ground_truth_rate:=0.0']
    if mode == 'lockstep':
        params += ['-p', 'time_mode:=lockstep', '-p', 'lockstep.timeout:=0.5']
    else:
        params += ['-p', 'time_mode:=realtime', '-p', 'real_time_factor:=100.0']
    proc = subprocess.Popen(
        [sys.executable, '-m', 'sim_bridge.node', '--ros-args', *params],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    context = Context()
    rclpy.init(context=context)
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    node = Node('sim_bridge_bench', context=context)
    clock = []
    node.create_subscription(Clock, '/clock', lambda m: clock.append(
        (time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)), qos)
    steering = SteeringCommand(joint_names=list(STEER_JOINTS), position=[0.0] * 4)
    wheel = WheelCommand(mode=WheelCommand.MODE_VELOCITY, joint_names=list(DRIVE_JOINTS),
                         velocity=[1.0] * 4)
    arm = ArmTorqueCommand(joint_names=list(ARM_JOINTS), effort=[0.0] * 6)
    pubs = (
        node.create_publisher(SteeringCommand, 'steering_command', qos),
        node.create_publisher(WheelCommand, 'wheel_command', qos),
        node.create_publisher(ArmTorqueCommand, 'arm_torque_command', qos),
    )

    def respond(msg: JointState) -> None:
        for m, pub in zip((steering, wheel, arm), pubs, strict=True):
            m.header.stamp = msg.header.stamp
            pub.publish(m)

    if mode == 'lockstep':
        node.create_subscription(JointState, 'joint_states', respond, qos)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        deadline = time.monotonic() + 40.0
        while len(clock) < 50 and time.monotonic() < deadline and proc.poll() is None:
            executor.spin_once(timeout_sec=0.05)
        if len(clock) < 50:
            return float('nan')
        start = len(clock) - 1
        end_wall = time.monotonic() + seconds
        while time.monotonic() < end_wall:
            executor.spin_once(timeout_sec=0.01)
        (w0, s0), (w1, s1) = clock[start], clock[-1]
        return (s1 - s0) / (w1 - w0)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        proc.send_signal(2)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()


def main(argv=None) -> int:
    """Run the benchmark and print the figures; returns 0 (1 if the plant misses the goal)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--quick', action='store_true', help='shorter runs')
    parser.add_argument('--no-node', action='store_true', help='skip the node benchmarks')
    args = parser.parse_args(argv)
    seconds = 2.0 if args.quick else 6.0
    print(f'load average: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} '
          f'(on {os.cpu_count()} CPUs)')
    print(f'{"case":58s} {"wall":>8s} {"CPU":>8s}   real-time factor')
    wall, cpu = mujoco_rtf(seconds)
    mj_cpu = cpu
    print(f'{"MuJoCo mj_step alone (reference: no Python at all)":58s} {wall:8.1f} {cpu:8.1f}')
    rows = [
        ('plant alone: physics + actuator models (odometry off)',
         PlantConfig(odometry_decimation=10**9), False),
        ('plant alone: default (wheel odometry at 1 kHz)', PlantConfig(), False),
        ('plant alone: default + robot_state() every period', PlantConfig(), True),
        ('plant alone: soil (rolling resistance, grousers)', PlantConfig(terrain=SOIL), False),
    ]
    results = {}
    cpu_rtf = {}
    for name, config, read in rows:
        wall, cpu = plant_rtf(config, seconds, read)
        results[name] = wall
        cpu_rtf[name] = cpu
        print(f'{name:58s} {wall:8.1f} {cpu:8.1f}')
    period = PlantConfig().control_period
    print('Python overhead over the bare mj_step calls, per control period (CPU time):')
    for name, cpu in cpu_rtf.items():
        extra = (period / cpu - period / mj_cpu) * 1e6
        print(f'  {name:56s} {extra:8.1f} us')
    if not args.no_node:
        for mode, name in (('realtime', 'node: free-running (realtime mode, factor 100 asked)'),
                           ('lockstep', 'node: lockstep with a trivial responder')):
            rtf = node_rtf(mode, seconds)
            print(f'{name:58s} {rtf:8.2f} {"-":>8s}')
    default = results['plant alone: default (wheel odometry at 1 kHz)']
    verdict = 'meets' if default >= GOAL_RTF else 'misses'
    print(f'goal: >= {GOAL_RTF:.0f}x for the plant alone (default) -> {verdict} it')
    return 0 if default >= GOAL_RTF else 1


if __name__ == '__main__':
    sys.exit(main())
