"""Fixtures of the experiments tests."""

import numpy as np
import pytest

from rover_wbc.experiments.run_log import Recorder


def _synthetic_log(n=400, dt=0.05, joint=True):
    """Return a log with every channel the runner records, with small constant errors."""
    rec = Recorder(n)
    for k in range(n):
        t = k * dt
        xi_des = np.array([0.05 * t, 0.1 * np.sin(0.2 * t), 0.02 * np.cos(0.2 * t)])
        xi = xi_des + np.array([0.01, -0.005, 0.002])
        T_des = np.eye(4)
        T_des[:3, 3] = (xi_des[0] + 0.5, xi_des[1], 0.6)
        T = T_des.copy()
        T[:3, 3] += (0.02, 0.0, -0.01)
        q = np.concatenate([xi, np.full(6, 0.3)])
        rec.record(
            t, q=q, xi_true=xi + 0.001, v_body_true=np.zeros(3), T_world_ee_true=T,
            T_odom_ee=T, T_odom_ee_des=T_des,
            q_des=np.concatenate([xi_des, np.full(6, 0.3)]) if joint else np.full(9, np.nan),
            x_tilde=np.zeros(6), q_tilde=np.zeros(9), s=np.zeros(7), tau=np.zeros(7),
            V=1.0, V_kin=0.2, V_pot=0.5, V_ns=0.3, beta_ref=0.1, kappa_ref=0.0, v_ref=0.05,
            beta=0.1, kappa=0.0, v=0.05, tau_wgc=0.0, phase=1, saturated=np.zeros(5),
            arm_torques=np.zeros(6), wheel_torques=np.zeros(4), wheel_rates_cmd=np.zeros(4),
            steering_cmd=np.zeros(4), steering=np.zeros(4), wheel_rates=np.zeros(4),
            arm_efforts=np.zeros(6), wrench_base=np.zeros(6), wrench_ee=np.zeros(6),
            step_time=1e-4,
        )
    return rec.finish({'label': 'synthetic', 'trajectory_start_s': 0.5,
                       'trajectory_end_s': 15.0})


@pytest.fixture()
def synthetic_log():
    """Return a factory of synthetic run logs ``(n=400, dt=0.05, joint=True) -> RunLog``."""
    return _synthetic_log
