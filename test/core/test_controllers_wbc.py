"""WholeBodyController: API, phases, bad input, safe stop and the analytic reference rates."""

import math

import numpy as np
import pytest

from rover_wbc.controller_config import ControllerConfig
from rover_wbc.description import RobotDescription, RoverGeometry
from rover_wbc.exceptions import (
    ConfigError,
    InfeasibleError,
    NonFiniteError,
    ShapeError,
    TrajectoryError,
)
from rover_wbc.ideal_plant import IdealPlant
from rover_wbc.robot_state import Phase, PlatformMode, RobotState
from rover_wbc.trajectories import minimum_jerk_joint, minimum_jerk_task
from rover_wbc.whole_body_controller import WholeBodyController
from rover_wbc.whole_body_model import WholeBodyModel

Q0 = np.array([0.0, 0.0, 0.0, 0.0, 2.9, 1.3, -2.07, 1.4, 0.0])
TILTED = RobotDescription(RoverGeometry(arm_mount_rpy=(0.0, math.pi / 4, 0.0)))


def setup(params=None, description=TILTED):
    cfg = ControllerConfig.default().with_parameters(params or {})
    ctrl = WholeBodyController(WholeBodyModel(description), cfg)
    plant = IdealPlant(WholeBodyModel(description), Q0)
    return ctrl, plant


def cycle(ctrl, plant, n, dt=1e-3):
    out = []
    for _ in range(n):
        cmd, d = ctrl.step(plant.state())
        plant.apply(cmd, d, dt)
        out.append((cmd, d))
    return out


def test_first_step_holds_the_measured_pose():
    ctrl, plant = setup()
    cmd, d = ctrl.step(plant.state())
    assert d.phase is Phase.HOLD and ctrl.phase is Phase.HOLD
    assert np.allclose(d.x_tilde, 0.0, atol=1e-12)
    assert np.allclose(d.T_odom_ee, d.T_odom_ee_des)
    assert cmd.platform_mode is PlatformMode.TORQUE
    # Holding: the pose stays put (gravity compensated).
    _, d = cycle(ctrl, plant, 300)[-1]
    assert np.linalg.norm(d.x_tilde[:3]) < 1e-4


def test_analytic_reference_rates_match_finite_differences():
    """v̇_ref, β̇_ref, κ̇_ref from the differentiated condition (with J̇), not from differences."""
    ctrl, plant = setup({'task.omega_x': [2.0] * 6, 'task.l_ns': [1.0] * 3})
    ctrl.reset(plant.state())
    T0 = ctrl.current_reference.T_odom_ee.copy()
    T1 = T0.copy()
    T1[:3, 3] += (0.3, 0.15, 0.05)
    T1[:3, :3] = T1[:3, :3] @ np.array(
        [[math.cos(0.3), -math.sin(0.3), 0], [math.sin(0.3), math.cos(0.3), 0], [0, 0, 1]])
    ctrl.set_trajectory(minimum_jerk_task(T0, T1, 3.0, t0=0.0, q_y_start=Q0[6:],
                                          q_y_goal=Q0[6:] + 0.2))
    dt = 1e-3
    diags = [d for _, d in cycle(ctrl, plant, 2500, dt)]
    checked = 0
    for k in range(1, len(diags) - 1):
        a, b, c = diags[k - 1], diags[k], diags[k + 1]
        if a.saturated or b.saturated or c.saturated or a.singular or b.singular or c.singular:
            continue
        for name, dname in (('v_ref', 'v_ref_dot'), ('beta_ref', 'beta_ref_dot'),
                            ('kappa_ref', 'kappa_ref_dot')):
            fd = (getattr(c, name) - getattr(a, name)) / (2 * dt)
            scale = max(abs(getattr(x, dname)) for x in diags) + 1e-9
            assert abs(getattr(b, dname) - fd) < 0.02 * scale, (k, name)
        checked += 1
    assert checked > 500


def test_bad_inputs_raise_named_errors():
    ctrl, plant = setup()
    with pytest.raises(ShapeError, match='state: expected shape'):
        ctrl.step({'q': Q0})
    q = Q0.copy()
    q[3] = math.nan
    with pytest.raises(NonFiniteError, match=r'q: non-finite entries at index \(3,\)'):
        RobotState(0.0, q, np.zeros(9), np.zeros(4), np.zeros(4))
    ctrl.reset(plant.state())
    joint = minimum_jerk_joint(Q0, Q0 + 0.1, 1.0)
    with pytest.raises(TrajectoryError, match='task control mode needs a TaskTrajectory'):
        ctrl.set_trajectory(joint)
    T0 = ctrl.current_reference.T_odom_ee
    wrong_ns = minimum_jerk_task(T0, T0, 1.0, q_y_start=[0.0, 0.0], null_space_joints=(5, 6))
    with pytest.raises(TrajectoryError, match='null-space joints'):
        ctrl.set_trajectory(wrong_ns)
    with pytest.raises(TrajectoryError, match='start_time: must be finite'):
        ctrl.set_trajectory(minimum_jerk_task(T0, T0, 1.0), start_time=math.inf)
    with pytest.raises(ConfigError, match='platform_mode'):
        ctrl.set_platform_mode('hover')
    with pytest.raises(ConfigError, match='expected a ControllerConfig'):
        ctrl.set_config({'platform_mode': 'velocity'})
    with pytest.raises(InfeasibleError, match='resume'):
        ctrl.resume()


def test_read_only_change_refused_while_tracking_and_config_applies_at_boundary():
    ctrl, plant = setup()
    ctrl.reset(plant.state())
    T0 = ctrl.current_reference.T_odom_ee.copy()
    ctrl.set_trajectory(minimum_jerk_task(T0, T0, 2.0))
    cycle(ctrl, plant, 5)
    with pytest.raises(ConfigError, match="read-only parameters \\('control_mode',\\)"):
        ctrl.set_config(ctrl.config.with_parameters({'control_mode': 'joint'}))
    new = ctrl.config.with_parameters({'task.k_trans': [500.0, 500.0, 500.0]})
    ctrl.set_config(new)
    assert ctrl.config.task.k_trans == (750.0,) * 3  # not before the next cycle
    cycle(ctrl, plant, 1)
    assert ctrl.config is new


def test_hold_resume_and_stop():
    ctrl, plant = setup()
    ctrl.reset(plant.state())
    T0 = ctrl.current_reference.T_odom_ee.copy()
    T1 = T0.copy()
    T1[0, 3] += 0.1
    ctrl.set_trajectory(minimum_jerk_task(T0, T1, 1.0))
    cycle(ctrl, plant, 300)
    ctrl.hold()
    _, d = cycle(ctrl, plant, 200)[-1]
    held = ctrl.current_reference.T_odom_ee.copy()
    assert d.phase is Phase.HOLD and d.v_ref == 0.0
    ctrl.resume()
    _, d = cycle(ctrl, plant, 1)[-1]
    assert d.phase is Phase.TRACKING
    assert np.linalg.norm(ctrl.current_reference.T_odom_ee[:3, 3] - held[:3, 3]) < 1e-3
    ctrl.stop('operator')
    cmd, d = ctrl.step(plant.state())
    assert d.phase is Phase.STOPPED and d.fault == 'operator'
    assert np.all(cmd.wheel_torques == 0.0) and np.all(cmd.wheel_rates == 0.0)
    assert np.all(cmd.steering_rates == 0.0)
    with pytest.raises(InfeasibleError, match='stopped'):
        ctrl.set_trajectory(minimum_jerk_task(T0, T1, 1.0))
    ctrl.reset(plant.state())
    assert ctrl.phase is Phase.HOLD and ctrl.fault == ''


def test_non_finite_internal_result_gives_a_finite_safe_stop(monkeypatch):
    ctrl, plant = setup()
    ctrl.reset(plant.state())
    ctrl.step(plant.state())

    def broken(*args, **kwargs):
        return np.full(7, np.nan)

    monkeypatch.setattr(ctrl.context, 'feedforward', broken)
    cmd, d = ctrl.step(plant.state())
    assert d.phase is Phase.STOPPED and 'non-finite' in d.fault
    for arr in (cmd.steering_angles, cmd.steering_rates, cmd.wheel_torques, cmd.wheel_rates,
                cmd.arm_torques):
        assert np.isfinite(arr).all()
    assert np.abs(cmd.arm_torques).max() <= 30.5
    # Latched: stays stopped although the law works again.
    monkeypatch.undo()
    _, d = ctrl.step(plant.state())
    assert d.phase is Phase.STOPPED


def test_joint_mode_controller_with_exp1_preset():
    from pathlib import Path

    cfg = ControllerConfig.from_file(Path(__file__).resolve().parents[2] / 'config' / 'exp1.yaml')
    ctrl = WholeBodyController(WholeBodyModel(RobotDescription.default()), cfg)
    plant = IdealPlant(WholeBodyModel(RobotDescription.default()), Q0)
    ctrl.reset(plant.state())
    q1 = Q0.copy()
    q1[0] += 0.1
    with pytest.raises(TrajectoryError, match='joint control mode needs a JointTrajectory'):
        ctrl.set_trajectory(minimum_jerk_task(np.eye(4), np.eye(4), 1.0))
    ctrl.set_trajectory(minimum_jerk_joint(Q0, q1, 2.0))
    out = cycle(ctrl, plant, 2500, dt=2e-3)
    d = out[-1][1]
    assert d.phase is Phase.REGULATION
    assert abs(d.q_tilde[0]) < 0.02 and np.abs(d.q_tilde[3:]).max() < 0.01  # arm held


def test_diagnostics_are_frozen_and_validated():
    import dataclasses

    ctrl, plant = setup()
    _, d = ctrl.step(plant.state())
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.V = 1.0
    with pytest.raises(ValueError):
        d.s[0] = 1.0  # read-only array
    assert dataclasses.replace(d, V=2.0).V == 2.0  # the validating constructor accepts it
    with pytest.raises(ShapeError, match='s: expected shape'):
        dataclasses.replace(d, s=np.zeros(6))
    with pytest.raises(NonFiniteError, match='V_kin'):
        dataclasses.replace(d, V_kin=math.nan)
