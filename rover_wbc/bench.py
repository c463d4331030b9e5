"""Benchmark of one task-space controller step against the bare pinocchio calls it needs.

Run ``python -m rover_wbc.bench`` (options: ``--steps``, ``--config``). It runs
the task-space controller in closed loop with the ideal plant
(:mod:`rover_wbc.ideal_plant`) on a tracking trajectory and, at every cycle,
times

* the controller step, ``WholeBodyController.step(state)`` (model update,
  kinematic condition and its derivative, damping, torque law, platform
  command, diagnostics), and
* the floor: the pinocchio calls that step needs, bare, on the same state
  (joint Jacobians with their time variation and forward kinematics, the
  end-effector frame, its Jacobian and Jacobian time variation, CRBA, the
  Coriolis matrix, gravity).

It prints mean, p50 and p99 of both, and as its last line
``step_p50_us=<f> step_p99_us=<f> floor_p50_us=<f> ratio=<f>`` with
ratio = step p50 / floor p50. BLAS is limited to one thread (OpenBLAS threads
even 7x7 triangular solves, which costs milliseconds on a loaded machine);
the ROS node should run with ``OPENBLAS_NUM_THREADS=1`` as well.
"""

from __future__ import annotations

import os

for _var in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    os.environ.setdefault(_var, '1')

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from rover_wbc.controller_config import ControllerConfig  # noqa: E402
from rover_wbc.controllers.coordinate_splitting import solve_split  # noqa: E402
from rover_wbc.description import RobotDescription  # noqa: E402
from rover_wbc.ideal_plant import IdealPlant  # noqa: E402
from rover_wbc.trajectories import minimum_jerk_task  # noqa: E402
from rover_wbc.whole_body_controller import WholeBodyController  # noqa: E402
from rover_wbc.whole_body_model import WholeBodyModel  # noqa: E402

Q0 = np.array([0.0, 0.0, 0.0, 0.0, 2.9, 1.3, -2.07, 1.4, 0.0])
"""Start configuration: platform at the origin, arm away from singularities."""
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _split_is_admissible(model: WholeBodyModel, config: ControllerConfig) -> bool:
    model.update(Q0, np.zeros(9))
    ns = config.task.null_space_joints
    y = np.array([2 + j for j in ns])
    x = np.array([0, 1, 2] + [2 + j for j in range(1, 7) if j not in ns])
    J = model.J_nu
    _, _, singular = solve_split(J, J, x, y, np.zeros(6), np.zeros(6), np.zeros(3), np.zeros(3))
    return not singular


def _floor(model: WholeBodyModel, q: np.ndarray, q_dot: np.ndarray, clock=time.perf_counter):
    """Time the bare pinocchio calls of one step, s."""
    pm, data, fid = model.pin_model, model.pin_data, model.ee_frame_id
    qp = model.pin_configuration(q)
    c, s = qp[2], qp[3]
    nu = np.concatenate(([c * q_dot[0] + s * q_dot[1], -s * q_dot[0] + c * q_dot[1]], q_dot[2:]))
    t0 = clock()
    pin.computeJointJacobiansTimeVariation(pm, data, qp, nu)
    pin.updateFramePlacement(pm, data, fid)
    pin.getFrameJacobian(pm, data, fid, _LWA)
    pin.getFrameJacobianTimeVariation(pm, data, fid, _LWA)
    pin.crba(pm, data, qp)
    pin.computeCoriolisMatrix(pm, data, qp, nu)
    pin.computeGeneralizedGravity(pm, data, qp)
    return clock() - t0


def _stats(name: str, x: np.ndarray) -> str:
    us = x * 1e6
    return (f'{name:6s} mean {us.mean():8.2f} us   p50 {np.percentile(us, 50):8.2f} us   '
            f'p99 {np.percentile(us, 99):8.2f} us   max {us.max():9.2f} us')


def main(argv=None) -> int:
    """Run the benchmark; see the module docstring."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=6000, help='timed cycles (>= 5000)')
    parser.add_argument('--clock', choices=('wall', 'cpu'), default='wall',
                        help='wall: time.perf_counter (default); cpu: the thread CPU time, '
                             'which leaves out time the thread waited for a core on a '
                             'loaded machine')
    parser.add_argument('--config', default=None,
                        help='ROS 2 parameter file of the controller (default: built-in '
                             'defaults, the Exp. 2 gains)')
    args = parser.parse_args(argv)
    if args.steps < 5000:
        parser.error('--steps must be at least 5000')
    description = RobotDescription.default()
    config = (ControllerConfig.from_file(args.config) if args.config
              else ControllerConfig.default())
    model = WholeBodyModel(description)
    note = ''
    if not _split_is_admissible(model, config):
        config = config.with_parameters({'task.null_space_joints': [1, 5, 6]})
        note = (' (null-space joints 4-6 are not an admissible split for this arm mount; '
                'using 1, 5, 6)')
    ctrl = WholeBodyController(model, config)
    plant = IdealPlant(WholeBodyModel(description), Q0)
    dt = 1e-3
    ctrl.reset(plant.state())
    T0 = ctrl.current_reference.T_odom_ee.copy()
    T1 = T0.copy()
    T1[:3, 3] += (0.4, 0.15, 0.0)
    duration = args.steps * dt
    ctrl.set_trajectory(minimum_jerk_task(T0, T1, duration, t0=0.0))
    print(f'rover_wbc.bench: task-space step, {config.platform_mode.value} mode, damping '
          f'{config.damping.method}, null space {config.task.null_space_joints}{note}; '
          f'{args.steps} cycles, {args.clock} clock, BLAS threads '
          f'{os.environ.get("OPENBLAS_NUM_THREADS")}, load average '
          f'{os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs')
    clock = time.perf_counter if args.clock == 'wall' else time.thread_time
    floor_model = WholeBodyModel(description)
    for _ in range(200):  # warm-up
        _floor(floor_model, plant.q, plant.q_dot())
    steps = np.empty(args.steps)
    floors = np.empty(args.steps)
    flagged = 0
    for k in range(args.steps):
        state = plant.state()
        floors[k] = _floor(floor_model, state.q, state.q_dot, clock)
        t0 = clock()
        cmd, diag = ctrl.step(state)
        steps[k] = clock() - t0
        flagged += diag.singular or diag.saturated
        plant.apply(cmd, diag, dt)
    print(_stats('step', steps))
    print(_stats('floor', floors))
    print(f'final error {np.linalg.norm(diag.x_tilde[:3]) * 1e3:.3f} mm, phase '
          f'{diag.phase.value}, cycles with a limit or the v->0 policy active: {flagged}')
    p50, p99 = np.percentile(steps, 50) * 1e6, np.percentile(steps, 99) * 1e6
    f50 = np.percentile(floors, 50) * 1e6
    print(f'step_p50_us={p50:.2f} step_p99_us={p99:.2f} floor_p50_us={f50:.2f} '
          f'ratio={p50 / f50:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
