"""The drives get no command through misaligned wheels (Assumption 2 check)."""

import math

import numpy as np
import pytest

from rover_wbc.controllers.kinematic_condition import PlatformReference
from rover_wbc.controllers.platform_interface import (
    ALIGNED_ERROR,
    MISALIGNED_ERROR,
    alignment_gate,
)


def test_gate_is_one_when_aligned_or_unmeasured():
    assert alignment_gate([0.1, 0.2, -0.3, 0.0], None) == 1.0
    assert alignment_gate([0.1, 0.2, -0.3, 0.0], [0.1, 0.2, -0.3, 0.0]) == 1.0
    assert alignment_gate([0.0] * 4, [ALIGNED_ERROR * 0.99] * 4) == 1.0


def test_a_flipped_wheel_on_the_same_line_is_aligned():
    assert alignment_gate([1.7 - math.pi] * 4, [1.7] * 4) == pytest.approx(1.0)


def test_gate_falls_linearly_to_zero_with_the_worst_wheel():
    mid = 0.5 * (ALIGNED_ERROR + MISALIGNED_ERROR)
    assert alignment_gate([0.0] * 4, [0.0, 0.0, mid, 0.0]) == pytest.approx(0.5)
    assert alignment_gate([0.0] * 4, [0.0, MISALIGNED_ERROR, 0.0, 0.0]) == 0.0
    assert alignment_gate([0.0] * 4, [0.0, 0.0, 0.0, 0.5 * math.pi]) == 0.0


@pytest.mark.parametrize('mode', ['torque', 'velocity'])
def test_drive_command_is_zero_while_a_wheel_turns(wb_model, mode):
    from rover_wbc.controller_config import ControllerConfig
    from rover_wbc.controllers.platform_interface import SteeringMemory
    from rover_wbc.controllers.platform_torque_mode import PlatformTorqueMode
    from rover_wbc.controllers.platform_velocity_mode import PlatformVelocityMode
    from rover_wbc.steering_kinematics import SteeringKinematics

    limits = ControllerConfig.default().limits
    steering = SteeringKinematics(wb_model.description.geometry)
    cls = PlatformTorqueMode if mode == 'torque' else PlatformVelocityMode
    iface = cls(steering, limits, SteeringMemory())
    ref = PlatformReference(v=0.2, beta=0.3, kappa=0.0, v_dot=0.0, beta_dot=0.0,
                            kappa_dot=0.0)
    tau = np.array([30.0, 0, 0, 0, 0, 0, 0])
    iface.memory.measured = [0.3] * 4
    aligned = iface.command(tau, ref).command
    iface.memory.measured = [0.3, 0.3, 0.3 + 0.5 * math.pi, 0.3]
    turning = iface.command(tau, ref).command
    if mode == 'torque':
        assert np.all(np.abs(aligned.wheel_torques) > 0.1)
        np.testing.assert_array_equal(turning.wheel_torques, 0.0)
    else:
        assert np.all(np.abs(aligned.wheel_rates) > 0.1)
        np.testing.assert_array_equal(turning.wheel_rates, 0.0)
    np.testing.assert_allclose(turning.steering_angles, aligned.steering_angles)
