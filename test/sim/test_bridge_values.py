"""Bridge value types and message filling (ROS-free parts of rover_wbc.bridge)."""

import mujoco
import numpy as np
import pytest

from rover_wbc.bridge import BackendState, JointStateSample, OdometrySample
from rover_wbc.bridge.state_messages import quaternion_xyzw, seconds_to_ns, set_stamp_ns
from rover_wbc.exceptions import ConfigError, NonFiniteError, ShapeError


def test_quaternion_matches_mujoco_on_random_rotations():
    rng = np.random.default_rng(4)
    for _ in range(200):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, q)
        x, y, z, w = quaternion_xyzw(R.reshape(3, 3))
        expected = q if q[0] >= 0 else -q  # wxyz, w >= 0
        np.testing.assert_allclose([w, x, y, z], expected, atol=1e-9)


def test_odometry_sample_planar_and_checks():
    s = OdometrySample.planar(1.5, (1.0, 2.0, np.pi / 2), (0.1, 0.0, 0.2),
                              pose_covariance=np.diag([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(s.T_parent_base[:3, 3], (1.0, 2.0, 0.0))
    np.testing.assert_allclose(s.T_parent_base[:2, 0], (0.0, 1.0), atol=1e-12)
    np.testing.assert_allclose(s.twist_base, (0.1, 0, 0, 0, 0, 0.2))
    assert s.pose_covariance[0, 0] == 1.0 and s.pose_covariance[5, 5] == 3.0
    assert s.frame == 'odom' and s.child_frame == 'base_link'
    skewed = np.eye(4)
    skewed[0, 1] = 0.5
    with pytest.raises(ConfigError):
        OdometrySample(0.0, skewed, np.zeros(6))
    with pytest.raises(ShapeError):
        OdometrySample(0.0, np.eye(3), np.zeros(6))
    with pytest.raises(NonFiniteError):
        JointStateSample(float('nan'), np.zeros(14), np.zeros(14), np.zeros(14))
    with pytest.raises(ConfigError):
        BackendState(joints='q', odom=s)


def test_stamps():
    class Stamp:
        sec = nanosec = 0

    st = Stamp()
    set_stamp_ns(st, seconds_to_ns(12.000000001))
    assert (st.sec, st.nanosec) == (12, 1)
