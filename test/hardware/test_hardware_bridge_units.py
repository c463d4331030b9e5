"""Hardware bridge parts that need no bus: the arm hold, settings, diagnostics, start-up errors."""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
import yaml

from rover_wbc.exceptions import ConfigError, NonFiniteError, ShapeError
from rover_wbc.hardware.bridge import (
    CAN_BUS,
    ETHERCAT_BUS,
    ArmHold,
    BridgeSettings,
    BusFaultReport,
    BusReport,
    BusState,
    HardwareBackend,
)
from rover_wbc.hardware.bridge.bridge_diagnostics import (
    ERROR,
    OK,
    STALE,
    WARN,
    bus_level_and_message,
    bus_status,
    watchdog_level_and_message,
)
from rover_wbc.hardware.bridge.bridge_settings import resolve_path

REPO = Path(__file__).resolve().parents[2]
Q_ARM = np.array([4.8, 2.9, 1.0, 4.2, 1.4, 1.3])


@pytest.fixture(scope='module')
def model():
    from rover_wbc.description import RobotDescription
    from rover_wbc.whole_body_model import WholeBodyModel

    return WholeBodyModel(RobotDescription.default())


# ------------------------------------------------------------------------------ ArmHold ----
def test_arm_gravity_is_the_gradient_of_the_potential_energy(model):
    hold = ArmHold(model)
    g = hold.gravity(Q_ARM)
    data = model.pin_model.createData()

    def potential(q_arm):
        q = model.pin_configuration(np.concatenate(([0.0, 0.0, 0.0], q_arm)))
        return pin.computePotentialEnergy(model.pin_model, data, q)

    h = 1e-6
    numeric = [(potential(Q_ARM + h * e) - potential(Q_ARM - h * e)) / (2 * h)
               for e in np.eye(6)]
    np.testing.assert_allclose(g, numeric, atol=1e-5)
    assert np.linalg.norm(g) > 0.1     # not trivially zero


def test_hold_torques_are_gravity_plus_pd_and_clipped(model):
    k = np.array([100.0, 100.0, 100.0, 20.0, 20.0, 20.0])
    d = np.array([10.0, 10.0, 10.0, 1.0, 1.0, 1.0])
    hold = ArmHold(model, k, d, torque_limits=[30.5, 30.5, 30.5, 6.8, 6.8, 6.8])
    g = hold.gravity(Q_ARM)
    # The first call latches the pose: at rest there only gravity is compensated.
    np.testing.assert_allclose(hold.torques(Q_ARM, np.zeros(6)), np.clip(
        g, -hold.torque_limits, hold.torque_limits))
    np.testing.assert_array_equal(hold.q_hold, Q_ARM)
    dq = np.array([0.01, -0.02, 0.0, 0.03, 0.0, -0.01])
    v = np.array([0.1, 0.0, -0.2, 0.0, 0.3, 0.0])
    expected = hold.gravity(Q_ARM + dq) - k * dq - d * v
    np.testing.assert_allclose(hold.torques(Q_ARM + dq, v), expected, atol=1e-12)
    # Far from the hold pose the torques stop at the limits.
    tau = hold.torques(Q_ARM + 1.0, np.zeros(6))
    assert np.all(np.abs(tau) <= hold.torque_limits + 1e-12)
    assert np.any(np.isclose(np.abs(tau), hold.torque_limits))


def test_hold_without_model_is_a_pure_pd_hold():
    hold = ArmHold(None, np.full(6, 2.0), np.full(6, 1.0))
    assert not hold.gravity_compensation
    hold.latch(np.zeros(6))
    np.testing.assert_allclose(hold.torques(np.full(6, 0.5), np.full(6, 0.25)), -1.25)


def test_hold_rejects_bad_gains(model):
    with pytest.raises(ConfigError, match='>= 0'):
        ArmHold(model, stiffness=[-1.0] * 6)
    with pytest.raises(ShapeError):
        ArmHold(model, damping=[1.0] * 5)
    with pytest.raises(NonFiniteError):
        ArmHold(model, torque_limits=[np.nan] * 6)
    with pytest.raises(ConfigError, match='> 0 Nm'):
        ArmHold(model, torque_limits=[0.0] * 6)
    with pytest.raises(ConfigError, match='WholeBodyModel'):
        ArmHold('model')


# ------------------------------------------------------------------------------ settings ---
def test_settings_are_checked():
    BridgeSettings()
    with pytest.raises(ConfigError, match='state_rate'):
        BridgeSettings(state_rate=0.0)
    with pytest.raises(ConfigError, match='state_rate'):
        BridgeSettings(state_rate=5000.0)
    with pytest.raises(ConfigError, match='reset_timeout'):
        BridgeSettings(reset_timeout=float('inf'))
    with pytest.raises(ConfigError, match='ethercat_config'):
        BridgeSettings(ethercat_config='')
    with pytest.raises(ShapeError):
        BridgeSettings(arm_hold_damping=(1.0, 2.0))


def _flatten(prefix: str, d: dict) -> dict:
    out = {}
    for key, value in d.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            out.update(_flatten(name + '.', value))
        else:
            out[name] = value
    return out


def test_params_file_has_exactly_the_node_parameters():
    from rover_wbc.hardware.bridge.bridge_settings import _PARAMETERS

    data = yaml.safe_load((REPO / 'config' / 'hardware_bridge.yaml').read_text())
    params = _flatten('', data['hardware_bridge']['ros__parameters'])
    declared = {name for name, _, _ in _PARAMETERS} | {'watchdog.timeout', 'watchdog.auto_resume'}
    assert set(params) == declared
    assert params['watchdog.auto_resume'] is False
    fields = {name: field for name, field, _ in _PARAMETERS}
    settings = BridgeSettings(**{fields[k]: tuple(v) if isinstance(v, list) else v
                                 for k, v in params.items() if k in fields})
    for path in (settings.ethercat_config, settings.arm_config):
        assert resolve_path(path).is_file()


def test_missing_configuration_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match='nosuch.yaml'):
        resolve_path(str(tmp_path / 'nosuch.yaml'))
    with pytest.raises(ConfigError, match='not found'):
        resolve_path('config/nosuch.yaml')


# ------------------------------------------------------------------------------ backend ----
def test_backend_rejects_parts_of_the_wrong_type(model):
    from rover_wbc.hardware.can_arm import ArmBusConfig, CanArmBus
    from rover_wbc.hardware.ethercat import EtherCatMaster, default_config_path, load_bus_config
    from rover_wbc.steering_kinematics import SteeringKinematics

    master = EtherCatMaster(load_bus_config(default_config_path()))
    arm = CanArmBus(ArmBusConfig.from_yaml(REPO / 'config' / 'arm_can.yaml'))
    kin = SteeringKinematics(model.description.geometry)
    hold = ArmHold(model)
    backend = HardwareBackend(master, arm, kin, hold, 0.004)
    assert backend.safe_stopped and not backend.started and backend.period == 0.001
    assert backend.faults() == ()
    assert [r.state for r in backend.reports()] == [BusState.STOPPED, BusState.STOPPED]
    with pytest.raises(ConfigError, match='ethercat'):
        HardwareBackend(arm, arm, kin, hold, 0.004)
    with pytest.raises(ConfigError, match='arm'):
        HardwareBackend(master, master, kin, hold, 0.004)
    with pytest.raises(ConfigError, match='arm_period_s'):
        HardwareBackend(master, arm, kin, hold, 0.0)
    with pytest.raises(ConfigError, match='WholeBodyCommand'):
        backend.write([0.0] * 14)
    ok, message = backend.reset()
    assert ok and 'no bus fault' in message


# ------------------------------------------------------------------------------ diagnostics
def test_bus_diagnostics_levels_name_the_device():
    fault = BusFaultReport(ETHERCAT_BUS, 'drive_fl', 'drive reports FAULT, error 0x2310', 1.0)
    level, message = bus_level_and_message(BusReport(ETHERCAT_BUS, 'eth1', BusState.FAULT,
                                                     fault))
    assert level == ERROR and 'drive_fl' in message and '~/reset' in message
    assert bus_level_and_message(BusReport(CAN_BUS, 'can0', BusState.RUNNING))[0] == OK
    assert bus_level_and_message(BusReport(CAN_BUS, 'can0', BusState.SAFE_STOP))[0] == WARN
    assert bus_level_and_message(BusReport(CAN_BUS, 'can0', BusState.STOPPED))[0] == STALE
    assert bus_level_and_message(BusReport(CAN_BUS, 'can0', BusState.RESETTING))[0] == WARN
    level, message = bus_level_and_message(BusReport(ETHERCAT_BUS, 'eth1', BusState.RUNNING,
                                                     warning='mode switch waits'))
    assert level == WARN and message == 'mode switch waits'

    class Status:
        pass

    class KeyValue:
        def __init__(self, key, value):
            self.key, self.value = key, value

    s = Status()
    bus_status(s, KeyValue, 'hardware_bridge',
               BusReport(ETHERCAT_BUS, 'eth1', BusState.FAULT, fault, values=(('cycles', '7'),)))
    assert s.name == 'hardware_bridge: EtherCAT wheel modules' and s.hardware_id == 'eth1'
    assert s.level == ERROR
    values = {kv.key: kv.value for kv in s.values}
    assert values['device'] == 'drive_fl' and values['state'] == 'fault'
    assert values['cycles'] == '7'


def test_watchdog_diagnostics():
    from rover_wbc.bridge.command_watchdog import WatchdogStatus

    level, message = watchdog_level_and_message(WatchdogStatus.TRIPPED, 0.05)
    assert level == WARN and '~/resume' in message and '0.05' in message
    assert watchdog_level_and_message(WatchdogStatus.ACTIVE, 0.05)[0] == OK


# ------------------------------------------------------------------------------ main() -----
@pytest.mark.ros
def test_main_reads_the_params_file_and_names_what_is_missing(tmp_path):
    params = tmp_path / 'bridge.yaml'
    params.write_text(yaml.safe_dump({'hardware_bridge': {'ros__parameters': {
        'arm_can': {'config': str(tmp_path / 'no_arm.yaml')}}}}))
    env = dict(os.environ, ROS_DOMAIN_ID=str(1 + (os.getpid() * 7 + 11) % 100))
    r = subprocess.run([sys.executable, '-m', 'rover_wbc.hardware.bridge.hardware_bridge_node',
                        '--ros-args', '--params-file', str(params)], cwd=REPO, env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1, r.stdout + r.stderr
    assert 'cannot start' in r.stderr and 'no_arm.yaml' in r.stderr
