"""The closed-loop runner with the MuJoCo plant, driven by a simple holding test controller."""

import numpy as np
import pytest

from rover_wbc.controller_diagnostics import ControllerDiagnostics
from rover_wbc.description import RobotDescription
from rover_wbc.exceptions import ConfigError
from rover_wbc.experiments.disturbance import DisturbanceSchedule, WrenchPulse
from rover_wbc.experiments.mujoco_plant import MujocoExperimentPlant
from rover_wbc.experiments.runner import PHASE_CODES, ClosedLoopRunner, RunSpec
from rover_wbc.robot_state import ControlMode, Phase, PlatformMode, WholeBodyCommand
from rover_wbc.trajectories.joint_trajectory import JointTrajectory
from sim_bridge.plant_config import PlantConfig


class HoldController:
    """Test double: steering straight, drives free (zero torque), arm PD on its start pose."""

    def reset(self, state):
        self.stamp = state.stamp
        self.q_hold = np.array(state.q)
        self.trajectory = None

    def set_trajectory(self, trajectory, start_time=None):
        self.trajectory = (trajectory, self.stamp)

    def step(self, state):
        self.stamp = state.stamp
        tau = 60.0 * (self.q_hold[3:] - state.q[3:]) - 4.0 * state.q_dot[3:]
        tau = np.clip(tau, -6.0, 6.0)
        cmd = WholeBodyCommand(np.zeros(4), np.zeros(4), PlatformMode.TORQUE, np.zeros(4),
                               np.zeros(4), tau)
        z = np.zeros
        diag = ControllerDiagnostics(
            stamp=state.stamp, phase=Phase.HOLD if self.trajectory is None else Phase.TRACKING,
            platform_mode=PlatformMode.TORQUE, control_mode=ControlMode.JOINT,
            x_tilde=z(6), q_tilde=z(9), s=z(7), tau=z(7), V=0.0, V_kin=0.0, V_pot=0.0,
            V_ns=0.0, V_dot_model=0.0, beta_ref=0.0, kappa_ref=0.0, v_ref=0.0, v_ref_dot=0.0,
            beta_ref_dot=0.0, kappa_ref_dot=0.0, beta=0.0, kappa=0.0, v=0.0, tau_wgc=0.0,
            saturated_torque=False, saturated_v_ref=False, saturated_kappa=False,
            saturated_steering_rate=False, singular=False, T_odom_ee=np.eye(4),
            T_odom_ee_des=np.eye(4))
        return cmd, diag


@pytest.fixture(scope='module')
def plant():
    return MujocoExperimentPlant(RobotDescription.default(), PlantConfig(settle_time=0.2))


def _hold_trajectory(state):
    q = np.tile(state.q, (2, 1))
    return JointTrajectory([0.1, 0.6], q)


def test_runner_records_every_channel_and_pushes_the_platform(plant):
    ctrl = HoldController()
    push = WrenchPulse('base', 0.1, 0.5, (100.0, 0.0, 0.0), ramp=0.1)
    spec = RunSpec('test', _hold_trajectory, duration=0.6, trajectory_start=0.1,
                   disturbances=DisturbanceSchedule((push,)), record_every=2)
    log = ClosedLoopRunner(ctrl, plant, progress_stream=None).run(spec)
    assert log.t.shape == (301,)
    assert log.t[0] == 0.0 and log.t[-1] == pytest.approx(0.6)
    # Handed over at trajectory_start (the double saw the previous cycle's stamp last).
    assert ctrl.trajectory[1] == pytest.approx(0.1, abs=1.5e-3)
    assert log['T_world_ee_true'].shape == (301, 4, 4)
    assert set(np.unique(log['phase'])) == {PHASE_CODES[Phase.HOLD], PHASE_CODES[Phase.TRACKING]}
    np.testing.assert_allclose(log['wrench_base'][150, 0], 100.0)
    # Free wheels steered straight: a push along x (about 2 m/s^2 on the ~50 kg rover for
    # 0.4 s) rolls it forward by centimetres, and the wheel odometry sees it too.
    assert log['xi_true'][-1, 0] > 0.03
    assert abs(log['q'][-1, 0] - log['xi_true'][-1, 0]) < 0.2 * log['xi_true'][-1, 0]
    # The joint reference was recorded from the trajectory start on.
    assert np.isnan(log['q_des'][0]).all() and np.isfinite(log['q_des'][-1]).all()
    assert log.meta['trajectory_end_s'] == pytest.approx(0.6)
    assert log.meta['real_time_factor'] > 0.0


def test_runner_rejects_bad_specs(plant):
    with pytest.raises(ConfigError):
        RunSpec('x', _hold_trajectory, duration=-1.0)
    with pytest.raises(ConfigError):
        RunSpec('x', _hold_trajectory, duration=1.0, trajectory_start=2.0)
    with pytest.raises(ConfigError):
        RunSpec('x', None, duration=1.0)
    with pytest.raises(ConfigError):
        ClosedLoopRunner(HoldController(), object())
    with pytest.raises(ConfigError):
        plant.set_wrench('wheel', np.zeros(6))
