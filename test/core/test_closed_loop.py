"""Closed loop on the ideal plant (eq. 8-9): convergence, eq. 17/43/54, passivity, regulation."""

import math

import numpy as np
import pytest

from rover_wbc.controller_config import ControllerConfig
from rover_wbc.description import RobotDescription, RoverGeometry
from rover_wbc.ideal_plant import IdealPlant
from rover_wbc.robot_state import Phase, PlatformMode
from rover_wbc.trajectories import JointTrajectory, TaskTrajectory, minimum_jerk_task
from rover_wbc.whole_body_controller import WholeBodyController
from rover_wbc.whole_body_model import WholeBodyModel

DT = 1e-3
Q0 = np.array([0.0, 0.0, 0.0, 0.0, 2.9, 1.3, -2.07, 1.4, 0.0])
NS = (4, 5, 6)  # the paper's split (Exp. 2); joint 6 alone in regulation
TILTED = RobotDescription(RoverGeometry(arm_mount_rpy=(0.0, math.pi / 4, 0.0)))
UPRIGHT = RobotDescription(RoverGeometry(arm_mount_rpy=(0.0, 0.0, 0.0)))
"""Arm base pitched by 45°: joint 1 is not parallel to the platform yaw axis, so the
paper's coordinate split (joints 4-6 as null space) is admissible (docs/controller.md)."""
FAST = {'task.omega_x': [2.0] * 6, 'task.l_ns': [1.0] * 3}


def make(params=None, description=None, q0=Q0, beta0=0.0):
    description = description or TILTED
    cfg = ControllerConfig.default().with_parameters(params or {})
    ctrl = WholeBodyController(WholeBodyModel(description), cfg)
    plant = IdealPlant(WholeBodyModel(description), q0, beta0=beta0)
    ctrl.reset(plant.state())
    return ctrl, plant


def run(ctrl, plant, duration, ext=None, dt=DT):
    """Step controller and plant; ext(plant, t) -> τ_con (7,). Returns diagnostics and τ_con."""
    diags, taus = [], []
    for _ in range(int(round(duration / dt))):
        state = plant.state()
        cmd, d = ctrl.step(state)
        assert np.isfinite(cmd.arm_torques).all() and np.isfinite(cmd.wheel_torques).all()
        tau_con = np.zeros(7) if ext is None else ext(plant, state.stamp)
        diags.append(d)
        taus.append(tau_con)
        plant.apply(cmd, d, dt, tau_ext=tau_con)
    return diags, np.array(taus)


def line_trajectory(T0, q_y, velocity, duration=4.0, offset=(0.03, 0.0, -0.02), ns=NS):
    """EE moving at constant ``velocity`` (3,), starting ``offset`` away from T0."""
    times = np.linspace(0.0, duration, 5)
    poses = []
    for t in times:
        T = T0.copy()
        T[:3, 3] += np.asarray(offset) + np.asarray(velocity) * t
        poses.append(T)
    twists = np.tile(np.concatenate((velocity, np.zeros(3))), (5, 1))
    return TaskTrajectory(times, poses, twists=twists, q_y=np.tile(q_y, (5, 1)),
                          null_space_joints=ns)


def vdot_errors(diags, taus=None, dt=DT):
    """|measured dV/dt − (model + sᵀτ_con)| on cycles with no limit active, and the scale."""
    V = np.array([d.V for d in diags])
    model = np.array([d.V_dot_model for d in diags])
    if taus is not None:
        model = model + np.array([d.s @ t for d, t in zip(diags, taus)])
    flagged = np.array([d.saturated or d.singular for d in diags])
    ok = ~(flagged[1:] | flagged[:-1])
    meas = (V[1:] - V[:-1]) / dt
    pred = 0.5 * (model[1:] + model[:-1])
    return np.abs(meas - pred)[ok], np.abs(pred[ok]).max(), meas, pred, ok


def assert_matches(err, scale, max_rel=0.05, median_rel=0.005):
    """Measured dV/dt equals the model up to the first-order integration error (dt = 1 ms)."""
    assert err.max() < max_rel * scale
    assert np.median(err) < median_rel * scale


@pytest.mark.parametrize('mode', ['torque', 'velocity'])
def test_task_tracking_converges_exponentially_and_matches_eq54(mode):
    ctrl, plant = make(dict(FAST, platform_mode=mode))
    T0 = ctrl.current_reference.T_odom_ee.copy()
    traj = line_trajectory(T0, Q0[6:] + 0.05, (0.1, 0.03, 0.0))
    ctrl.set_trajectory(traj)
    diags, _ = run(ctrl, plant, 2.0)
    V = np.array([d.V for d in diags])
    assert all(d.phase is Phase.TRACKING for d in diags)
    # Exponential decay of the storage function (eq. 49, 54).
    assert V[500] < 0.3 * V[0] and V[1000] < 0.1 * V[0] and V[1999] < 0.02 * V[0]
    e0 = np.linalg.norm(diags[0].x_tilde[:3])
    assert e0 > 0.03 and np.linalg.norm(diags[-1].x_tilde[:3]) < 0.15 * e0
    if mode == 'torque':
        err, scale, _, _, ok = vdot_errors(diags)
        assert ok.mean() > 0.8
        assert_matches(err, scale)


def test_joint_tracking_converges_and_matches_eq17():
    params = {'control_mode': 'joint', 'joint.omega': [1.0] * 9, 'damping.method': 'scalar'}
    ctrl, plant = make(params)
    q_start = Q0 + np.array([0.04, -0.03, 0.03, 0.05, -0.05, 0.05, 0.05, -0.05, 0.05])
    rate = np.array([0.1, 0.02, 0.02, 0.05, 0.0, 0.0, 0.0, 0.0, 0.05])
    times = np.linspace(0.0, 3.0, 4)
    traj = JointTrajectory(times, [q_start + rate * t for t in times],
                           velocities=np.tile(rate, (4, 1)), accelerations=np.zeros((4, 9)))
    ctrl.set_trajectory(traj)
    diags, _ = run(ctrl, plant, 2.0)
    V = np.array([d.V for d in diags])
    assert V[1999] < 0.2 * V[0]
    assert np.abs(diags[-1].q_tilde).max() < 0.01
    err, scale, _, _, ok = vdot_errors(diags)
    assert ok.mean() > 0.8
    assert_matches(err, scale)


def test_passivity_with_external_wrench():
    """With τ_con ≠ 0: dV/dt = sᵀτ_con − sᵀHs − ... ≤ sᵀτ_con (Remark 3)."""
    ctrl, plant = make(FAST)
    T0 = ctrl.current_reference.T_odom_ee.copy()
    ctrl.set_trajectory(line_trajectory(T0, Q0[6:], (0.1, 0.0, 0.0), offset=(0, 0, 0)))
    wrench = np.array([5.0, -3.0, 8.0, 0.3, 0.0, -0.2])

    def ext(p, t):
        # A smooth push (sin² window) so that ZOH sampling of the supply stays accurate.
        w = math.sin(math.pi * (t - 0.3)) ** 2 if 0.3 <= t < 1.3 else 0.0
        return p.wrench_to_tau(w * wrench)

    diags, taus = run(ctrl, plant, 1.6, ext)
    err, scale, meas, pred, ok = vdot_errors(diags, taus)
    supply = np.array([d.s @ t for d, t in zip(diags, taus)])
    supply = 0.5 * (supply[1:] + supply[:-1])
    assert np.abs(supply).max() > 0.05  # the force did work on the system
    assert_matches(err, scale)
    assert (meas[ok] <= supply[ok] + 0.05 * scale).all()


@pytest.mark.parametrize('variant', ['kinematic', 'impedance'])
def test_regulation_after_stop_locks_steering_and_converges(variant):
    ctrl, plant = make(dict(FAST, **{'regulation.variant': variant}))
    T0 = ctrl.current_reference.T_odom_ee.copy()
    T1 = T0.copy()
    T1[:3, 3] += (0.25, 0.1, 0.03)
    traj = minimum_jerk_task(T0, T1, 1.5, t0=0.0, q_y_start=Q0[6:],
                             null_space_joints=NS)
    ctrl.set_trajectory(traj)
    diags, _ = run(ctrl, plant, 1.6)
    # Push the robot off the goal at the stop so that regulation has work to do.
    plant.v[1:] += 0.05
    more, _ = run(ctrl, plant, 3.0)
    reg = [d for d in more if d.phase is Phase.REGULATION]
    assert len(reg) == len(more)
    betas = {d.beta_ref for d in reg}
    kappas = {d.kappa_ref for d in reg}
    assert len(betas) == 1 and len(kappas) == 1  # ϕ_ref locked
    assert all(d.beta_ref_dot == 0.0 and d.kappa_ref_dot == 0.0 for d in reg)
    final = more[-1]
    assert np.linalg.norm(final.x_tilde[:3]) < 2e-3
    assert np.linalg.norm(final.x_tilde[3:]) < 1e-2
    assert np.allclose(final.T_odom_ee_des, T1)
    if variant == 'kinematic':
        err, scale, _, _, ok = vdot_errors(more)
        assert ok.mean() > 0.9
        assert_matches(err, scale)
    else:
        assert all(d.v_ref == 0.0 for d in reg)


def test_upright_mount_needs_joint_1_in_the_null_space():
    """Upright mount: joint 1 ∥ platform yaw. Split (1, 5, 6) is admissible there."""
    params = dict(FAST, **{'task.null_space_joints': [1, 5, 6]})
    ctrl, plant = make(params, description=UPRIGHT)
    T0 = ctrl.current_reference.T_odom_ee.copy()
    traj = line_trajectory(T0, Q0[[3, 7, 8]] + 0.05, (0.1, 0.03, 0.0), ns=(1, 5, 6))
    ctrl.set_trajectory(traj)
    diags, _ = run(ctrl, plant, 1.5)
    assert not any(d.singular for d in diags)
    V = np.array([d.V for d in diags])
    assert V[-1] < 0.05 * V[0]


def test_upright_mount_with_456_is_flagged_singular_but_stays_bounded():
    ctrl, plant = make({'task.omega_x': [2.0] * 6}, description=UPRIGHT)
    T0 = ctrl.current_reference.T_odom_ee.copy()
    traj = line_trajectory(T0, Q0[6:], (0.1, 0.0, 0.0), ns=(4, 5, 6))
    ctrl.set_trajectory(traj)
    diags, _ = run(ctrl, plant, 1.0)
    assert all(d.singular for d in diags)
    assert np.linalg.norm(diags[-1].x_tilde[:3]) < 0.02


def test_platform_reversal_drives_backwards_without_steering_jump():
    """v_ref passes through 0 and changes sign; β_ref stays continuous (no π flip), no NaN."""
    params = {'control_mode': 'joint', 'joint.omega': [1.0] * 9, 'damping.method': 'scalar'}
    ctrl, plant = make(params)
    qa, qb = Q0.copy(), Q0.copy()
    qb[0] += 0.15
    qb[1] += 0.02
    traj = JointTrajectory((0.0, 1.5, 3.0), [qa, qb, qa])
    ctrl.set_trajectory(traj)
    diags, _ = run(ctrl, plant, 3.0, dt=2e-3)
    v = np.array([d.v_ref for d in diags])
    beta = np.array([d.beta_ref for d in diags])
    lim = ctrl.config.limits
    assert v.max() > 0.05 and v.min() < -0.05
    assert np.all(np.isfinite(beta)) and np.all(np.isfinite(v))
    dbeta = np.abs(np.angle(np.exp(1j * np.diff(beta))))
    assert dbeta.max() <= lim.beta_rate_max * 2e-3 + 1e-9
    assert np.abs(beta).max() < 0.5  # drove backwards instead of turning the wheels by π
    assert any(d.singular for d in diags)  # the v → 0 policy was active at the reversal


def test_turn_on_the_spot_request_stays_bounded():
    """A pure heading change needs κ → ∞ (Assumption 1 fails): κ_ref bounded, no NaN."""
    params = {'control_mode': 'joint', 'joint.omega': [1.0] * 9, 'damping.method': 'scalar'}
    ctrl, plant = make(params)
    qb = Q0.copy()
    qb[2] += 0.5
    ctrl.set_trajectory(JointTrajectory((0.0, 2.0), [Q0, qb]))
    diags, _ = run(ctrl, plant, 2.0, dt=2e-3)
    lim = ctrl.config.limits
    kappa = np.array([d.kappa_ref for d in diags])
    rates = np.array([ctrl.steering.geometry.steering_rate_limit])
    assert np.isfinite(kappa).all() and np.abs(kappa).max() <= lim.kappa_max + 1e-12
    assert all(np.isfinite(d.V) for d in diags)
    cmd, _ = ctrl.step(plant.state())
    assert np.abs(cmd.steering_rates).max() <= rates[0] + 1e-12


def test_momentum_observer_compensates_a_wheel_ground_force():
    """A constant resisting force along v: the observer estimates it and the error shrinks."""
    results = {}
    for model in ('none', 'observer'):
        ctrl, plant = make(dict(FAST, **{'wgc.model': model, 'wgc.observer_gain': 10.0}))
        T0 = ctrl.current_reference.T_odom_ee.copy()
        ctrl.set_trajectory(
            line_trajectory(T0, Q0[6:], (0.1, 0.0, 0.0), offset=(0, 0, 0))
        )

        def ext(p, t):
            tau = np.zeros(7)
            tau[0] = -40.0 * math.tanh(p.v[0] / 0.01)
            return tau

        diags, _ = run(ctrl, plant, 2.0, ext)
        err = np.array([np.linalg.norm(d.x_tilde[:3]) for d in diags[1000:]])
        results[model] = (err.mean(), diags[-1])
    assert results['observer'][0] < 0.5 * results['none'][0]
    assert results['observer'][1].tau_wgc == pytest.approx(-40.0, rel=0.1)
    assert results['none'][1].tau_wgc == 0.0


def test_platform_mode_switch_is_refused_while_moving_and_accepted_at_rest():
    from rover_wbc.exceptions import InfeasibleError

    ctrl, plant = make(FAST)
    run(ctrl, plant, 0.05)
    ctrl.set_platform_mode('velocity')
    cmd, _ = ctrl.step(plant.state())
    assert cmd.platform_mode is PlatformMode.VELOCITY
    T0 = ctrl.current_reference.T_odom_ee.copy()
    ctrl.set_trajectory(line_trajectory(T0, Q0[6:], (0.2, 0.0, 0.0), offset=(0, 0, 0)))
    run(ctrl, plant, 0.5)
    with pytest.raises(InfeasibleError, match='platform mode switch refused'):
        ctrl.set_platform_mode('torque')
