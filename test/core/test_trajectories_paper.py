"""The paper's Exp. 1-3 references (reconstructions documented in paper_trajectories)."""

import math

import numpy as np
import pytest

from rover_wbc.exceptions import TrajectoryError
from rover_wbc.trajectories import JointTrajectory, TaskTrajectory
from rover_wbc.trajectories.paper_trajectories import (
    exp1_platform_sinusoid,
    exp2_cartesian,
    exp3_line,
    ramped_progress,
)
from rover_wbc.trajectories.so3 import exp3, make_pose

T_START = make_pose(exp3((0.0, 2.9, 0.3)), (0.6, 0.1, 0.5))
Q_START = np.array((1.0, 2.0, 0.6, 0.0, 3.0, 1.2, -0.4, 0.5, 2.8))


def dense(traj, n=1201):
    return [traj.sample(t) for t in np.linspace(traj.start_time, traj.end_time, n)]


def test_ramped_progress_profile():
    t = np.linspace(0.0, 12.0, 1201)
    s, sd, sdd, total = ramped_progress(t, 10.0, 1.0, 2.0)
    assert total == 12.0
    assert s[0] == 0.0 and s[-1] == pytest.approx(10.0)
    assert sd[0] == 0.0 and sd[-1] == pytest.approx(0.0)
    assert sd[600] == 1.0 and sdd[600] == 0.0
    np.testing.assert_allclose(np.gradient(s, t)[1:-1], sd[1:-1], atol=1e-4)
    np.testing.assert_allclose(np.gradient(sd, t)[1:-1], sdd[1:-1], atol=1e-3)
    with pytest.raises(TrajectoryError, match='too short'):
        ramped_progress(t, 1.0, 1.0, 2.0)


def test_exp1_starts_at_the_measured_pose_and_drives_at_0_05_m_per_s():
    traj = exp1_platform_sinusoid(Q_START, t0=3.0)
    assert isinstance(traj, JointTrajectory)
    start = traj.sample(3.0)
    np.testing.assert_allclose(start.q, Q_START, atol=1e-12)
    np.testing.assert_allclose(start.q_dot, 0.0, atol=1e-12)
    c, s = math.cos(Q_START[2]), math.sin(Q_START[2])
    samples = dense(traj)
    for ref in samples[400:-400]:  # cruise phase: x-speed in the start frame is 0.05 m/s
        dx, dy = ref.q_dot[:2]
        assert c * dx + s * dy == pytest.approx(0.05, abs=1e-9)
        # θ follows the path tangent.
        heading = math.atan2(dy, dx)
        assert (heading - ref.q[2] + math.pi) % (2 * math.pi) - math.pi == pytest.approx(
            0.0, abs=1e-6)
        np.testing.assert_allclose(ref.q[3:], Q_START[3:], atol=1e-12)
    lateral = [(-s * (r.q[0] - Q_START[0]) + c * (r.q[1] - Q_START[1])) for r in samples]
    assert max(lateral) == pytest.approx(0.25, abs=1e-4) and min(lateral) > -1e-9
    end = traj.sample(traj.end_time)
    assert end.stopped
    np.testing.assert_allclose(end.q[:2], Q_START[:2] + 4.0 * np.array((c, s)), atol=1e-9)
    traj.check_limits(v_max=0.06, omega_max=0.1)


def test_exp1_derivatives_are_consistent():
    traj = exp1_platform_sinusoid(Q_START)
    h = 1e-4
    for t in np.linspace(0.5, traj.end_time - 0.5, 40):
        a, b, c = traj.sample(t - h), traj.sample(t + h), traj.sample(t)
        np.testing.assert_allclose(c.q_dot, (b.q - a.q) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(c.q_ddot, (b.q_dot - a.q_dot) / (2 * h), atol=1e-7)


def test_exp2_periodic_motion_rise_and_stop():
    traj = exp2_cartesian(T_START, q_y_start=(-0.4, 0.5, 2.8), t0=1.0)
    assert isinstance(traj, TaskTrajectory)
    assert traj.end_time == pytest.approx(1.0 + 2 * 20.0 + 3.0)
    samples = dense(traj)
    speeds = [np.linalg.norm(r.twist_odom[:3]) for r in samples]
    assert 0.135 < max(speeds) < 0.145  # "up to 0.14 m/s" (Section IV.C.1)
    for r in samples:  # other DOF constant
        np.testing.assert_allclose(r.rotation, T_START[:3, :3], atol=1e-12)
        np.testing.assert_allclose(r.twist_odom[3:], 0.0, atol=1e-12)
        np.testing.assert_allclose(r.q_y, (-0.4, 0.5, 2.8), atol=1e-12)
    offsets = np.array([r.position - T_START[:3, 3] for r in samples])
    assert offsets[:, 0].max() == pytest.approx(0.45, abs=1e-3)
    assert offsets[:, 0].min() == pytest.approx(-0.45, abs=1e-3)
    assert offsets[:, 1].max() == pytest.approx(0.40, abs=1e-3)
    assert np.all(np.diff(offsets[:, 2]) >= -1e-12)  # monotonic 10 cm ramp in z
    final = traj.sample(traj.end_time + 5.0)
    assert final.stopped
    np.testing.assert_allclose(final.position - T_START[:3, 3], (0.0, 0.0, 0.10), atol=1e-9)
    np.testing.assert_allclose(traj.sample(traj.end_time - 1e-6).twist_odom, 0.0, atol=1e-6)


def test_exp2_abrupt_variant_keeps_speed_until_the_stop():
    traj = exp2_cartesian(T_START, ramp_time=0.0, n_periods=1.25)
    assert np.linalg.norm(traj.sample(0.0).twist_odom[:3]) > 0.13
    just_before = traj.sample(traj.end_time - 1e-6)
    assert np.linalg.norm(just_before.twist_odom[:3]) > 0.05
    after = traj.sample(traj.end_time)
    assert after.stopped and np.array_equal(after.twist_odom, np.zeros(6))


def test_exp2_interpolation_matches_the_analytic_curve():
    traj = exp2_cartesian(T_START, ramp_time=0.0, n_periods=1.0)
    w = 2 * math.pi / 20.0
    for t in np.linspace(0.05, 19.95, 37):
        expect = (0.45 * math.sin(w * t), 0.2 * (1 - math.cos(w * t)), 0.1 * t / 20.0)
        np.testing.assert_allclose(traj.sample(t).position - T_START[:3, 3], expect, atol=1e-8)


def test_exp3_line_at_minus_5_cm_per_s():
    traj = exp3_line(T_START, q_y_start=(0.0, 0.1, 0.2))
    assert traj.duration == pytest.approx(40.0)
    mid = traj.sample(20.0)
    np.testing.assert_allclose(mid.twist_odom, (-0.05, 0, 0, 0, 0, 0), atol=1e-12)
    end = traj.sample(40.0)
    np.testing.assert_allclose(end.position - T_START[:3, 3], (-1.9, 0.0, 0.0), atol=1e-9)
    np.testing.assert_allclose(end.rotation, T_START[:3, :3], atol=1e-12)
    assert traj.sample(0.0).twist_odom[0] == 0.0
    traj.check_limits(v_max=0.05, omega_max=0.01)


@pytest.mark.parametrize(
    'call, match',
    [
        (lambda: exp1_platform_sinusoid(np.zeros(8)), 'q_start'),
        (lambda: exp1_platform_sinusoid(Q_START, speed=0.0), 'speed'),
        (lambda: exp1_platform_sinusoid(Q_START, wavelength=-1.0), 'wavelength'),
        (lambda: exp2_cartesian(T_START, period=0.0), 'period'),
        (lambda: exp2_cartesian(np.eye(3)), 'T_start'),
        (lambda: exp3_line(T_START, velocity=0.0), 'velocity'),
        (lambda: exp3_line(T_START, direction=(0, 0, 0)), 'direction'),
        (lambda: exp3_line(T_START, duration=3.0, ramp_time=2.0), 'shorter than two ramps'),
        (lambda: exp3_line(T_START, knot_spacing=0.0), 'knot_spacing'),
    ],
)
def test_bad_arguments(call, match):
    with pytest.raises(TrajectoryError, match=match):
        call()
