"""The hardware bridge node against emulated EtherCAT slaves and emulated CAN drives.

The node runs in this process (the CAN emulator's ``virtual`` bus does not
cross processes), built from YAML files like on the rover; the EtherCAT
emulator runs in its own process in a network namespace (skipped where that
cannot be created: not root, or no ``ip``). A client node publishes the
three commands and receives ``joint_states``, ``odom`` and ``/diagnostics``.

No test asserts how fast anything happens; each waits, with a deadline, for
what must happen.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from rover_wbc.names import ALL_JOINTS, ARM_JOINTS, DRIVE_JOINTS, STEER_JOINTS

pytestmark = pytest.mark.ros

ERROR = b'\x02'
WARN = b'\x01'


@pytest.fixture(scope='module')
def ros_domain(request):
    """Return a ROS domain id private to this module (from the pid and the module name)."""
    seed = sum(ord(c) for c in request.module.__name__)
    return 1 + (os.getpid() * 7 + seed) % 100


@pytest.fixture
def rig(tmp_path, ros_domain):
    """Yield a running BridgeRig (skipped without netns/veth); always closed afterwards."""
    from test_hardware_bridge_rig import BridgeRig, skip_reason

    reason = skip_reason()
    if reason:
        pytest.skip(reason)
    r = BridgeRig(tmp_path, ros_domain)
    try:
        yield r
    finally:
        r.close()


def _status(rig, title: str, since: int = 0):
    """Newest diagnostic status whose name ends with ``title`` (or None)."""
    found = [s for s in rig.client.statuses(since) if s.name.endswith(title)]
    return found[-1] if found else None


def _error_naming(rig, device: str, since: int):
    from test_hardware_bridge_rig import wait_for

    def find():
        return next((s for s in rig.client.statuses(since)
                     if s.level == ERROR and device in s.message
                     and any(kv.key == 'device' and device in kv.value for kv in s.values)),
                    None)
    return wait_for(find, 5.0)


VELOCITY = 1      # WheelCommand.MODE_VELOCITY
TORQUE = 0


def _wheel_rates(rig) -> np.ndarray:
    """Wheel rates of the emulated drives, rad/s, DRIVE_JOINTS order."""
    emu = rig.emulated_ethercat()
    return np.array([emu[j]['velocity'] / rig.counts_per_rad(j) for j in DRIVE_JOINTS])


def _wheels_stopped(rig) -> bool:
    return bool(np.all(np.abs(_wheel_rates(rig)) < 0.01))


def _wheels_at(rig, rate: float) -> bool:
    return bool(np.all(np.abs(_wheel_rates(rig) - rate) < 0.02))


def _check_limits(rig, steps: bool = True) -> None:
    """No value outside the configured limits ever reached an emulated device.

    ``steps``: also check the steering target's step per cycle (the rate
    limit). A safe stop sets the target to the measured position, a step back
    by the drive's tracking lag that is not a command; tests with a stop
    while steering moves check the steps before the stop.
    """
    emu = rig.emulated_ethercat()
    cfg = rig.ethercat_config
    for joint in STEER_JOINTS:
        s = cfg.slave(joint)
        log = emu[joint]['log']
        cpr = s.scaling.counts_per_rad
        if log['target_position_min'] is not None:
            assert log['target_position_min'] >= s.limits.position_min_rad * cpr - 1, joint
            assert log['target_position_max'] <= s.limits.position_max_rad * cpr + 1, joint
        if steps:
            assert log['max_position_step'] <= s.limits.velocity_max_rad_s * \
                cfg.cycle_period_s * cpr + 1, joint
    for joint in DRIVE_JOINTS:
        s = cfg.slave(joint)
        log = emu[joint]['log']
        assert log['target_torque_absmax'] <= s.limits.torque_max_nm / \
            s.scaling.rated_torque_nm * 1000.0, joint
        assert log['target_velocity_absmax'] <= s.limits.velocity_max_rad_s * \
            s.scaling.counts_per_rad + 1, joint
    for joint, drive in zip(ARM_JOINTS, rig.drives, strict=True):
        limit = rig.arm_config.drive(joint).max_torque_permille
        assert max((abs(t) for t in drive.received_torques), default=0) <= limit, joint


def test_topics_types_and_state(rig):
    from test_hardware_bridge_rig import wait_for

    c = rig.client
    assert wait_for(lambda: c.joint_state_count > 50 and c.odom_count > 50, 5.0)
    js, odom = c.joint_states, c.odom
    assert list(js.name) == list(ALL_JOINTS)
    assert len(js.position) == len(js.velocity) == len(js.effort) == 14
    assert odom.header.frame_id == 'odom' and odom.child_frame_id == 'base_link'
    assert len(odom.pose.covariance) == 36 and len(odom.twist.covariance) == 36
    assert odom.twist.covariance[0] > 0.0     # the twist fit's covariance is published
    topics = dict(rig.node.get_topic_names_and_types())
    expected = {
        '/joint_states': 'sensor_msgs/msg/JointState',
        '/odom': 'nav_msgs/msg/Odometry',
        '/steering_command': 'rover_wbc_msgs/msg/SteeringCommand',
        '/wheel_command': 'rover_wbc_msgs/msg/WheelCommand',
        '/arm_torque_command': 'rover_wbc_msgs/msg/ArmTorqueCommand',
        '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
    }
    for name, kind in expected.items():
        assert topics.get(name) == [kind], name
    services = dict(rig.node.get_service_names_and_types_by_node('hardware_bridge', '/'))
    assert services['/hardware_bridge/resume'] == ['std_srvs/srv/Trigger']
    assert services['/hardware_bridge/reset'] == ['std_srvs/srv/Trigger']
    # The stamp is the measurement time, on the node's clock (not in the future).
    now = rig.node.get_clock().now().nanoseconds
    stamp = js.header.stamp.sec * 10**9 + js.header.stamp.nanosec
    assert 0 <= now - stamp < 5 * 10**9
    # Without any command the bridge is in its safe stop: wheels get zero targets.
    assert rig.backend.safe_stopped and _wheels_stopped(rig)


def test_commands_reach_the_drives_within_limits(rig):
    from test_hardware_bridge_rig import Command, wait_for

    c = rig.client
    # Everything far beyond the limits: steering 3.5 rad (range ±2.9), wheel rates
    # 20 rad/s (limit 6), arm joint 1 +45 Nm (limit 30.5), joint 6 -20 Nm (limit 6.8).
    c.command = Command(steering=(3.5, -3.5, 0.3, -0.3), wheel_mode=VELOCITY,
                        wheel_velocity=(20.0, -20.0, 1.0, 0.0),
                        arm=(45.0, 0.0, 0.0, 0.0, 0.0, -20.0))
    c.publishing = True
    assert rig.wait_running()
    # Steering moves at its rate limit towards the clamped targets; the small ones are reached.
    assert wait_for(lambda: c.joint_states.position[2] > 0.29, 5.0)
    assert wait_for(lambda: c.joint_states.position[0] > 0.5, 5.0)
    assert wait_for(lambda: abs(_wheel_rates(rig)[0] - 6.0) < 0.02, 3.0)
    rates = _wheel_rates(rig)
    assert rates[1] == pytest.approx(-6.0, abs=0.02)
    assert rates[2] == pytest.approx(1.0, abs=0.02) and rates[3] == pytest.approx(0.0, abs=0.02)
    cfg1 = rig.arm_config.drive(ARM_JOINTS[0])
    cfg6 = rig.arm_config.drive(ARM_JOINTS[5])
    assert wait_for(lambda: rig.drives[0].target_torque == cfg1.max_torque_permille, 2.0)
    assert wait_for(lambda: rig.drives[5].target_torque == -cfg6.max_torque_permille, 2.0)
    # The motion comes back in joint_states (rover_wbc joint order).
    js = c.joint_states
    assert js.velocity[4] == pytest.approx(6.0, abs=0.05)
    assert js.velocity[8] > 0.0 and js.velocity[13] < 0.0
    emu = rig.emulated_ethercat()
    cpr = rig.counts_per_rad('drive_fl')
    assert emu['drive_fl']['log']['target_velocity_absmax'] == pytest.approx(6.0 * cpr, abs=1)
    _check_limits(rig)


def test_wheel_mode_switch_only_when_stopped(rig):
    from test_hardware_bridge_rig import Command, wait_for

    c = rig.client
    c.command = Command(wheel_mode=VELOCITY, wheel_velocity=(2.0, 2.0, 2.0, 2.0))
    c.publishing = True
    assert rig.wait_running()
    assert wait_for(lambda: _wheels_at(rig, 2.0), 3.0)
    since = len(c.diagnostics)
    # Torque mode while the wheels turn: refused; zero rate in velocity mode until they stop.
    c.command = Command(wheel_mode=TORQUE, wheel_torque=(20.0, 20.0, -20.0, 0.0))
    assert wait_for(lambda: rig.backend.mode_switch_refusals > 0, 3.0)
    assert wait_for(lambda: rig.emulated_ethercat()['drive_fl']['mode'] == 10, 5.0)  # CST
    assert wait_for(lambda: rig.emulated_ethercat()['drive_fl']['log'][
        'target_torque_absmax'] == 1000, 3.0)       # 20 Nm commanded: 5 Nm = 1000 per mille
    assert wait_for(lambda: any(
        s.level == WARN and 'waits for standstill' in s.message for s in c.statuses(since)
        if s.name.endswith('EtherCAT wheel modules')), 2.0)
    assert wait_for(lambda: c.joint_states.velocity[4] > 0.5, 3.0)   # driven by torque now
    _check_limits(rig)


def test_watchdog_trips_and_only_resume_leaves_it(rig):
    from test_hardware_bridge_rig import Command, wait_for

    c = rig.client
    c.command = Command(wheel_mode=VELOCITY, wheel_velocity=(1.0, 1.0, 1.0, 1.0))
    c.publishing = True
    assert rig.wait_running()
    assert wait_for(lambda: _wheels_at(rig, 1.0), 3.0)
    # odom is the wheel odometry: straight ahead at r·ω (r = 0.1 m), the pose advancing.
    from rover_wbc.description import RobotDescription

    radius = RobotDescription.default().geometry.wheel_radius
    assert wait_for(lambda: abs(c.odom.twist.twist.linear.x - radius) < 0.005, 2.0)
    x0 = c.odom.pose.pose.position.x
    assert wait_for(lambda: c.odom.pose.pose.position.x > x0 + 0.01, 2.0)
    assert abs(c.odom.twist.twist.linear.y) < 1e-3 and abs(c.odom.twist.twist.angular.z) < 1e-3
    c.publishing = False
    assert wait_for(lambda: rig.node.watchdog.status.value == 'tripped', 3.0)
    assert wait_for(lambda: _wheels_stopped(rig), 2.0)
    hold_writes = rig.backend.arm_hold_writes
    assert wait_for(lambda: rig.backend.arm_hold_writes > hold_writes + 5, 2.0)  # arm holds
    since = len(c.diagnostics)
    wd = wait_for(lambda: _status(rig, 'command watchdog', since), 3.0)
    assert wd.level == WARN and '~/resume' in wd.message
    # Fresh commands alone do not leave the trip on hardware.
    c.publishing = True
    assert wait_for(lambda: rig.node.watchdog.stale_channels(rig.node.command_time()) == (),
                    3.0)
    applied = rig.node.applied_commands
    wait_for(lambda: False, 0.3)
    assert rig.node.applied_commands == applied and rig.backend.safe_stopped
    assert _wheels_stopped(rig)
    response = c.call('resume')
    assert response.success, response.message
    assert wait_for(lambda: _wheels_at(rig, 1.0), 3.0)
    _check_limits(rig)


def test_drive_fault_safe_state_diagnostics_and_reset(rig):
    from test_hardware_bridge_rig import Command, wait_for

    c = rig.client
    c.command = Command(steering=(0.2, 0.2, 0.2, 0.2), wheel_mode=VELOCITY,
                        wheel_velocity=(1.0, 1.0, 1.0, 1.0), arm=(1.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    c.publishing = True
    assert rig.wait_running()
    assert wait_for(lambda: _wheels_at(rig, 1.0), 3.0)
    _check_limits(rig)
    since = len(c.diagnostics)
    rig.ecat.command('inject_fault', slave='drive_rl', code=0x2310)
    status = _error_naming(rig, 'drive_rl', since)
    assert status is not None, 'no /diagnostics ERROR naming drive_rl'
    assert '0x2310' in status.message
    assert wait_for(lambda: _wheels_stopped(rig), 2.0)
    # The arm, on the healthy bus, holds its pose instead of taking commands.
    assert wait_for(lambda: rig.backend.arm_hold_writes > 5, 2.0)
    assert rig.drives[0].target_torque != round(1.0 / 12.0 * 1000)
    # Resume is refused while the fault is outstanding; commands keep being refused.
    response = c.call('resume')
    assert not response.success and 'drive_rl' in response.message
    assert rig.backend.safe_stopped
    response = c.call('reset')
    assert response.success, response.message
    assert not rig.backend.faults()
    assert rig.backend.safe_stopped            # still stopped: resume is explicit
    response = c.call('resume')
    assert response.success, response.message
    assert wait_for(lambda: _wheels_at(rig, 1.0), 3.0)
    _check_limits(rig, steps=False)


def test_can_heartbeat_loss_stops_both_buses(rig):
    from test_hardware_bridge_rig import Command, wait_for

    c = rig.client
    c.command = Command(wheel_mode=VELOCITY, wheel_velocity=(1.0, 1.0, 1.0, 1.0),
                        arm=(2.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    c.publishing = True
    assert rig.wait_running()
    assert wait_for(lambda: _wheels_at(rig, 1.0), 3.0)
    since = len(c.diagnostics)
    rig.drives[2].stop_heartbeat()
    status = _error_naming(rig, 'j2n6s300_joint_3', since)
    assert status is not None, 'no /diagnostics ERROR naming j2n6s300_joint_3'
    assert 'heartbeat' in status.message
    # The arm drives are in their quick stop (damping hold); the wheels stop.
    assert wait_for(lambda: all(d.state.name == 'QUICK_STOP_ACTIVE' for i, d in
                                enumerate(rig.drives) if i != 2), 2.0)
    assert wait_for(lambda: _wheels_stopped(rig), 2.0)
    response = c.call('reset')
    assert response.success, response.message
    assert c.call('resume').success
    assert wait_for(lambda: rig.drives[0].target_torque > 0, 3.0)
    assert wait_for(lambda: _wheels_at(rig, 1.0), 3.0)
    _check_limits(rig)


def test_can_bus_off_is_named_and_reset(rig):
    from test_hardware_bridge_rig import Command, wait_for

    c = rig.client
    c.command = Command(wheel_mode=VELOCITY, wheel_velocity=(1.0, 1.0, 1.0, 1.0))
    c.publishing = True
    assert rig.wait_running()
    since = len(c.diagnostics)
    rig.can.send_error_frame('bus_off')
    channel = rig.arm_config.buses[0].channel
    status = _error_naming(rig, f'bus {channel}', since)
    assert status is not None, f'no /diagnostics ERROR naming bus {channel}'
    assert 'bus_off' in status.message
    assert wait_for(lambda: _wheels_stopped(rig), 2.0)
    response = c.call('reset')
    assert response.success, response.message
    assert c.call('resume').success
    assert wait_for(lambda: _wheels_at(rig, 1.0), 3.0)


def test_vanished_slave_is_named_and_recovered(rig):
    from test_hardware_bridge_rig import Command, wait_for

    c = rig.client
    c.command = Command(wheel_mode=VELOCITY, wheel_velocity=(0.5, 0.5, 0.5, 0.5))
    c.publishing = True
    assert rig.wait_running()
    assert wait_for(lambda: _wheels_at(rig, 0.5), 3.0)
    since = len(c.diagnostics)
    rig.ecat.command('drop', slave='steer_rr')
    status = _error_naming(rig, 'steer_rr', since)
    assert status is not None, 'no /diagnostics ERROR naming steer_rr'
    assert 'working counter' in status.message
    assert wait_for(lambda: _wheels_stopped(rig), 2.0)
    rig.ecat.command('restore', slave='steer_rr')
    response = c.call('reset')
    assert response.success, response.message
    assert c.call('resume').success
    assert wait_for(lambda: _wheels_at(rig, 0.5), 3.0)
    _check_limits(rig)


def test_main_runs_until_shutdown_and_closes_the_buses(tmp_path, ros_domain, monkeypatch):
    """``main()`` as on the rover (params file, probe node, spin loop), in this process."""
    import threading
    import uuid

    from can_emulator import EmulatedBus as CanBus
    from can_emulator import EmulatedDrive
    from ethercat_emulator import EmulatedBus as EcatBus
    from ethercat_emulator import specs_from_config
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from test_hardware_bridge_rig import (
        ARM_TEST_TIMING,
        arm_yaml,
        ethercat_yaml,
        make_client,
        skip_reason,
        wait_for,
    )
    import yaml

    from rover_wbc.hardware.bridge.hardware_bridge_node import main, spin
    from rover_wbc.hardware.can_arm import ArmBusConfig
    from rover_wbc.hardware.ethercat import load_bus_config

    reason = skip_reason()
    if reason:
        pytest.skip(reason)
    ecat_path = ethercat_yaml(tmp_path)
    channel = f'hbm-{uuid.uuid4().hex[:8]}'
    arm_path = arm_yaml(tmp_path, channel, ARM_TEST_TIMING)
    arm_config = ArmBusConfig.from_yaml(arm_path)
    closers = []
    try:
        ecat = EcatBus(specs_from_config(load_bus_config(ecat_path)))
        closers.append(ecat.close)
        drives = [EmulatedDrive(d.node_id, d.rated_torque_nm, d.counts_per_rev)
                  for d in arm_config.drives]
        can = CanBus(channel, drives)
        closers.append(can.close)
        params = tmp_path / 'hardware_bridge.yaml'
        params.write_text(yaml.safe_dump({'hardware_bridge': {'ros__parameters': {
            'ethercat': {'config': str(ecat_path), 'interface': ecat.interface},
            'arm_can': {'config': str(arm_path)}, 'state_rate': 250.0}}}))
        monkeypatch.setenv('ROS_DOMAIN_ID', str(ros_domain))
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=ros_domain)
        closers.append(lambda: rclpy.shutdown(context=context))
        client = make_client(context)
        closers.append(client.destroy_node)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(client)
        stop = threading.Event()
        spinner = threading.Thread(target=spin, args=(executor, context, stop), daemon=True)
        spinner.start()
        closers.append(lambda: (stop.set(), spinner.join(3.0)))
        seen = {}

        def stopper():
            seen['ok'] = wait_for(lambda: client.joint_state_count > 20, 30.0)
            seen['count'] = client.joint_state_count
            rclpy.shutdown()           # what SIGINT does through rclpy's signal handler

        threading.Thread(target=stopper, daemon=True).start()
        rc = main(['hardware_bridge', '--ros-args', '--params-file', str(params)])
        assert rc == 0
        assert seen.get('ok'), f'joint_states received: {seen.get("count")}'
        assert list(client.joint_states.name) == list(ALL_JOINTS)
        # Closed: EtherCAT slaves back in INIT with their drives switched off; the arm drives
        # got the quick stop before the CAN bus was closed.
        emu = ecat.status()
        assert all(s['al_status'] & 0x0F == 0x01 for s in emu.values()), emu
        assert all(s['state'] in (0x0040, 0x0000) for s in emu.values()), emu
        assert all(d.state.name in ('QUICK_STOP_ACTIVE', 'SWITCH_ON_DISABLED') for d in drives)
    finally:
        for closer in reversed(closers):
            try:
                closer()
            except Exception:  # noqa: BLE001 - keep closing the rest
                pass
