"""SimBackend: the RobotBackend interface on the plant, with the watchdog in a bridge loop."""

import numpy as np
import pytest

from rover_wbc.bridge import BackendState, CommandWatchdog, RobotBackend
from rover_wbc.exceptions import ConfigError
from rover_wbc.robot_state import PlatformMode, WholeBodyCommand
from sim_bridge.sim_backend import SimBackend


@pytest.fixture()
def backend(plant):
    return SimBackend(plant)


def _forward_command(plant, v=0.2):
    kin = plant.kinematics
    sol = kin.steering_angles(0.0, 0.0)
    return WholeBodyCommand(
        steering_angles=sol.angles,
        steering_rates=np.zeros(4),
        platform_mode=PlatformMode.VELOCITY,
        wheel_torques=np.zeros(4),
        wheel_rates=kin.wheel_rates(v, sol),
        arm_torques=np.zeros(6),
    )


def test_read_reports_the_bridge_values(backend):
    assert isinstance(backend, RobotBackend)
    state = backend.read()
    assert isinstance(state, BackendState)
    assert state.joints.position.shape == (14,)
    assert state.odom.frame == 'odom' and state.odom.child_frame == 'base_link'
    np.testing.assert_allclose(state.odom.T_parent_base[:2, 3],
                               state.ground_truth.T_parent_base[:2, 3], atol=1e-9)
    assert backend.period == pytest.approx(0.001)
    with pytest.raises(ConfigError):
        backend.write('stop')
    with pytest.raises(ConfigError):
        SimBackend('plant')


def test_clock_is_monotonic_across_reset(backend):
    backend.cycle()
    backend.cycle()
    assert backend.time_ns == 2_000_000
    backend.reset()
    assert backend.time_ns == 3_000_000
    backend.cycle()
    assert backend.read().stamp == pytest.approx(0.004)


def test_watchdog_loop_stops_the_rover_on_stale_commands(backend):
    """A bridge loop as in BridgeNode: commands stop coming -> safe stop."""
    plant = backend.plant
    watchdog = CommandWatchdog(timeout=0.05, auto_resume=True)
    command = _forward_command(plant)
    stopped_at = None
    for k in range(1500):
        now = backend.time
        if k < 800:  # the controller sends every cycle, then dies
            for c in watchdog.channels:
                watchdog.feed(c, now)
        check = watchdog.check(now)
        if check.ok:
            backend.write(command)
        elif not backend.safe_stopped:
            backend.safe_stop()
            stopped_at = k
        backend.cycle()
    assert watchdog.trip_count == 1
    assert abs(stopped_at - 850) <= 1  # last feed at k = 799, timeout 50 ms
    s = plant.state()
    assert s.safe_stopped
    np.testing.assert_allclose(s.wheel_rates, 0.0, atol=0.02)  # drives zero rate
    np.testing.assert_allclose(s.steering_angles, command.steering_angles, atol=0.02)
    assert plant.state().pose_planar[0] > 0.05  # it did drive before
    assert np.linalg.norm(s.arm_velocity) < 0.01  # arm safe hold
