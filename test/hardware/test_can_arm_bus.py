"""CanArmBus against emulated CiA 402 drives on a python-can virtual bus.

Synchronisation with the emulator's receive thread is by polling with a
deadline (:func:`wait_for`); no test asserts how fast anything happens,
only that it happens, in order, with the right values.
"""

from __future__ import annotations

import math
import time
import uuid

import can
from can.interfaces.virtual import VirtualBus
from can_emulator import EmulatedBus, EmulatedDrive, arm_config_data
import numpy as np
import pytest

from rover_wbc.exceptions import BusFaultError, ConfigError, NonFiniteError, ShapeError
from rover_wbc.hardware.can_arm import ArmBusConfig, CanArmBus
from rover_wbc.hardware.can_arm import protocol as p
from rover_wbc.hardware.cia402 import PowerState
from rover_wbc.names import ARM_JOINTS

# A heartbeat timeout with margin for a loaded 2-core test machine.
TEST_TIMING = {'arm_rate_hz': 200.0, 'heartbeat_period_s': 0.010, 'heartbeat_timeout_s': 0.060,
               'master_heartbeat_period_s': 0.010, 'drive_heartbeat_timeout_s': 0.100,
               'enable_timeout_s': 2.0}


def wait_for(predicate, timeout_s: float = 2.0, what: str = 'condition'):
    """Poll ``predicate`` until it is truthy; fail the test after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f'timed out waiting for {what}')
        time.sleep(0.002)


class Rig:
    """Emulated buses plus the master under test; closes everything on exit."""

    def __init__(self, layout: dict[str, tuple[str, ...]] | None = None, bus_factory=None,
                 drive_kwargs: dict | None = None, **overrides) -> None:
        tag = uuid.uuid4().hex[:8]
        layout = layout or {'arm': ARM_JOINTS}
        channels = {f'{name}-{tag}': joints for name, joints in layout.items()}
        self.config = ArmBusConfig.from_dict(
            arm_config_data(channels, **{**TEST_TIMING, **overrides}))
        self.emulated = []
        self._by_joint = {}
        for bus in self.config.buses:
            drives = []
            for joint in bus.joints:
                cfg = self.config.drive(joint)
                kwargs = dict((drive_kwargs or {}).get(joint, {}))
                rated = kwargs.pop('rated', cfg.rated_torque_nm)
                drive = EmulatedDrive(cfg.node_id, rated, cfg.counts_per_rev, **kwargs)
                self._by_joint[joint] = drive
                drives.append(drive)
            self.emulated.append(EmulatedBus(bus.channel, drives))
        self.arm = CanArmBus(self.config, bus_factory=bus_factory)

    def drive(self, joint: str) -> EmulatedDrive:
        return self._by_joint[joint]

    def drives(self) -> list[EmulatedDrive]:
        return [self.drive(j) for j in ARM_JOINTS]

    def enable_by_hand(self) -> None:
        """Open and enable without the cycle thread; wait until the last SYNC is processed."""
        self.arm.open()
        self.arm.enable()
        cycles = self.arm.stats().cycles
        wait_for(lambda: all(d.sync_count == cycles for d in self.drives()),
                 what='emulator caught up with the enable cycles')
        self.step_and_wait()

    def step_and_wait(self) -> None:
        """Run one cycle by hand and wait until every live drive's TPDOs are back."""
        self.arm.step()
        cycle = self.arm.stats().cycles
        wait_for(lambda: all(d.rx1_cycle == cycle and d.rx2_cycle == cycle
                             for d in self.arm._drives), what='TPDOs of the cycle')

    def close(self) -> None:
        self.arm.stop()
        for bus in self.emulated:
            bus.close()


@pytest.fixture
def rig_factory():
    rigs = []

    def make(**kwargs) -> Rig:
        rig = Rig(**kwargs)
        rigs.append(rig)
        return rig

    yield make
    for rig in rigs:
        rig.close()


def expected_permille(torque_nm: float, joint: str, config: ArmBusConfig) -> int:
    cfg = config.drive(joint)
    clipped = max(-cfg.torque_limit_nm, min(cfg.torque_limit_nm, torque_nm))
    value = round(clipped / cfg.rated_torque_nm * 1000.0)
    return max(-cfg.max_torque_permille, min(cfg.max_torque_permille, value))


def test_nmt_start_configures_every_drive(rig_factory):
    rig = rig_factory()
    rig.arm.open()
    for joint, drive in zip(ARM_JOINTS, rig.drives(), strict=True):
        cfg = rig.config.drive(joint)
        assert drive.nmt_state == 'OPERATIONAL'
        assert drive.param(p.IDX_PRODUCER_HEARTBEAT) == 10
        assert drive.param(p.IDX_MODES_OF_OPERATION) == p.CST and drive.mode_display == p.CST
        assert drive.param(p.IDX_MAX_TORQUE) == cfg.max_torque_permille
        assert drive.param(p.IDX_QUICK_STOP_OPTION) == p.QUICK_STOP_OPTION_HOLD
        assert drive.param(p.IDX_ABORT_CONNECTION) == p.ABORT_CONNECTION_QUICK_STOP
        assert drive.param(p.IDX_CYCLE_PERIOD) == 5000
        assert drive.param(p.IDX_CONSUMER_HEARTBEAT, 1) == (127 << 16) | 100
        assert drive.param(0x1600, 1) == 0x60400010 and drive.param(0x1600, 2) == 0x60710010
        assert drive.param(0x1A00, 1) == 0x60410010 and drive.param(0x1A00, 2) == 0x60640020
        assert drive.param(0x1A01, 1) == 0x606C0020 and drive.param(0x1A01, 2) == 0x60770010
        assert drive.param(0x1800, 1) == 0x180 + cfg.node_id
        assert drive.param(0x1802, 1) & (1 << 31)  # unused PDOs left disabled
        assert sorted(drive.rpdos) == [0x200 + cfg.node_id]
        assert [t.cob_id for t in drive.tpdos] == [0x180 + cfg.node_id, 0x280 + cfg.node_id]
        # Not enabled yet: no SYNC has been sent.
        assert drive.state is PowerState.SWITCH_ON_DISABLED


def test_enable_reaches_operation_enabled(rig_factory):
    rig = rig_factory()
    rig.arm.start()
    assert rig.arm.enabled
    assert all(d.state is PowerState.OPERATION_ENABLED for d in rig.drives())
    wait_for(lambda: rig.arm.read().drive_states == ('OPERATION_ENABLED',) * 6,
             what='OPERATION_ENABLED in read()')
    states = rig.arm.read()
    assert states.faults == () and not states.safe_mode


def test_torque_reaches_drives_scaled_and_limited(rig_factory):
    rig = rig_factory()
    rig.enable_by_hand()
    command = [1.2, -30.5, 40.0, 3.6, -7.0, 0.01]
    rig.arm.write(command)
    rig.step_and_wait()   # the RPDOs of this cycle carry the command; applied at its SYNC
    for joint, torque, drive in zip(ARM_JOINTS, command, rig.drives(), strict=True):
        expected = expected_permille(torque, joint, rig.config)
        assert drive.received_torques[-1] == expected
        applied = drive.applied_torques_nm[-1]
        assert applied == pytest.approx(expected * rig.config.drive(joint).rated_torque_nm / 1e3)
        assert abs(applied) <= rig.config.drive(joint).torque_limit_nm
    assert [d.received_torques[-1] for d in rig.drives()] == [100, -2541, 2541, 1000, -1888, 3]
    rig.step_and_wait()   # feedback reports the torque applied at the SYNC
    effort = rig.arm.read().effort_nm
    assert effort == pytest.approx([1.2, -30.492, 30.492, 3.6, -6.7968, 0.0108])


def test_feedback_arrives_in_si_units(rig_factory):
    rig = rig_factory()
    rig.enable_by_hand()
    targets = [(0.5, -0.25), (-1.0, 0.0), (2.0, 1.5), (math.pi, -3.0), (-0.001, 0.2),
               (0.0, 0.0)]
    for drive, (q, v) in zip(rig.drives(), targets, strict=True):
        with drive.lock:
            drive.position_rad, drive.velocity_rad_s = q, v
    rig.step_and_wait()
    states = rig.arm.read()
    step = 2 * math.pi / (1 << 20)
    for k, drive in enumerate(rig.drives()):
        # The master reports what the drive sampled at the SYNC (after its integration step).
        assert states.position_rad[k] == pytest.approx(drive.position_rad, abs=step)
        assert states.velocity_rad_s[k] == pytest.approx(drive.velocity_rad_s, abs=step)
        assert states.joint(ARM_JOINTS[k])[0] == states.position_rad[k]
    # Zero torque, no friction: velocities stay, positions moved by v * (k cycles of 5 ms).
    assert states.velocity_rad_s == pytest.approx([v for _, v in targets], abs=step)
    cycles = (0.5 - states.position_rad[0]) / (0.25 * 0.005)
    assert cycles == pytest.approx(round(cycles), abs=0.01) and round(cycles) >= 1
    assert not states.position_rad.flags.writeable


def test_commands_are_down_sampled_to_the_arm_rate(rig_factory):
    rig = rig_factory()
    rig.enable_by_hand()
    before = [d.rpdo_count for d in rig.drives()]
    for torque in (0.5, 1.0, 1.5):
        rig.arm.write([torque] * 6)   # three writes within one arm cycle
    rig.step_and_wait()
    assert [d.rpdo_count - b for d, b in zip(rig.drives(), before, strict=True)] == [1] * 6
    assert rig.drives()[0].received_torques[-1] == 125   # the latest write, 1.5 Nm / 12 Nm

    # With the cycle thread: writes at ~1 kHz, one RPDO per drive per SYNC at 200 Hz.
    rig.arm._start_thread()
    syncs_before = [d.sync_count for d in rig.drives()]
    rpdos_before = [d.rpdo_count for d in rig.drives()]
    writes = 0
    deadline = time.monotonic() + 0.3
    while time.monotonic() < deadline:
        rig.arm.write(np.full(6, 0.1 * (writes % 7)))
        writes += 1
        time.sleep(0.001)
    rig.arm._stop_thread()
    time.sleep(0.02)
    for d, s0, r0 in zip(rig.drives(), syncs_before, rpdos_before, strict=True):
        syncs, rpdos = d.sync_count - s0, d.rpdo_count - r0
        assert syncs > 0
        assert abs(rpdos - syncs) <= 1     # one command per arm cycle, however many writes
    assert writes > 2 * (rig.drives()[0].rpdo_count - rpdos_before[0])


def test_non_finite_or_malformed_command_is_never_sent(rig_factory):
    rig = rig_factory()
    rig.enable_by_hand()
    rig.arm.write([2.0] * 6)
    with pytest.raises(NonFiniteError, match='torques_nm'):
        rig.arm.write([1.0, math.nan, 1.0, 1.0, math.inf, 1.0])
    rig.step_and_wait()
    assert [d.received_torques[-1] for d in rig.drives()] == [0] * 6
    rig.arm.write([2.0] * 6)
    with pytest.raises(ShapeError):
        rig.arm.write([1.0] * 5)
    rig.step_and_wait()
    assert [d.received_torques[-1] for d in rig.drives()] == [0] * 6
    with pytest.raises(ConfigError, match='exactly the joints'):
        rig.arm.write({'j2n6s300_joint_1': 1.0})
    rig.arm.write(dict.fromkeys(ARM_JOINTS, 0.36))
    rig.step_and_wait()
    assert [d.received_torques[-1] for d in rig.drives()] == [30] * 3 + [100] * 3
    everything = [t for d in rig.drives() for t in d.received_torques]
    assert all(isinstance(t, int) for t in everything)


def test_heartbeat_loss_reaches_safe_state(rig_factory):
    rig = rig_factory()
    rig.arm.start()
    rig.arm.write([1.0, 1.0, 1.0, 0.3, 0.3, 0.3])
    wait_for(lambda: rig.drive(ARM_JOINTS[2]).received_torques
             and rig.drive(ARM_JOINTS[2]).received_torques[-1] == 83, what='command applied')
    lost = rig.drive(ARM_JOINTS[2])
    lost.stop_heartbeat()
    faults = wait_for(lambda: rig.arm.faults, what='heartbeat fault')
    fault = faults[0]
    assert fault.kind == 'heartbeat_lost'
    assert 'j2n6s300_joint_3' in fault.device and 'node 3' in fault.device
    # Detected no earlier than the timeout after the last heartbeat (loose upper bound only
    # against a stalled machine: the figure itself is printed by the benchmark).
    assert rig.config.heartbeat_timeout_s <= fault.latency_s
    assert fault.latency_s < rig.config.heartbeat_detection_bound_s + 0.5
    # Safe mode: every drive in QUICK STOP ACTIVE (damping hold), torque no longer commanded.
    wait_for(lambda: all(d.state is PowerState.QUICK_STOP_ACTIVE for d in rig.drives()),
             what='quick stop on every drive')
    assert [d.received_torques[-1] for d in rig.drives()] == [0] * 6
    for d in rig.drives():
        state, torque_nm, velocity_rad_s = d.last_step
        assert state is PowerState.QUICK_STOP_ACTIVE
        assert torque_nm == pytest.approx(-d.hold_damping * velocity_rad_s)   # damping hold
    # Commands to that bus stopped until reset.
    counts = [(d.rpdo_count, d.sync_count) for d in rig.drives()]
    time.sleep(0.1)
    assert [(d.rpdo_count, d.sync_count) for d in rig.drives()] == counts
    with pytest.raises(BusFaultError, match='j2n6s300_joint_3') as info:
        rig.arm.write([0.0] * 6)
    assert 'j2n6s300_joint_3' in info.value.device
    states = rig.arm.read()
    assert states.safe_mode and states.faults[0] is fault
    # Explicit reset: heartbeat producer restarted by the 0x1017 write, drives enabled again.
    rig.arm.reset()
    assert rig.arm.enabled and rig.arm.faults == ()
    assert all(d.state is PowerState.OPERATION_ENABLED for d in rig.drives())
    rig.arm.write([0.5] * 6)
    wait_for(lambda: lost.received_torques[-1] == 42, what='commands after reset')


def test_master_silence_makes_drives_quick_stop_by_themselves(rig_factory):
    rig = rig_factory()
    rig.arm.start()
    rig.arm._stop_thread()                      # the master hangs: no SYNC ...
    for link in rig.arm._links:                 # ... and no heartbeat
        link.master_heartbeat.stop()
        link.master_heartbeat = None
    wait_for(lambda: all(d.state is PowerState.QUICK_STOP_ACTIVE for d in rig.drives()),
             what='abort-connection quick stop')
    assert all(d.abort_connections == 1 for d in rig.drives())


def test_vanished_drive_is_named_and_others_hold(rig_factory):
    rig = rig_factory(layout={'a': ARM_JOINTS[:3], 'b': ARM_JOINTS[3:]})
    rig.arm.start()
    rig.arm.write([1.2] * 3 + [0.36] * 3)
    wait_for(lambda: all(d.received_torques and d.received_torques[-1] == 100
                         for d in rig.drives()), what='commands on both buses')
    rig.drive(ARM_JOINTS[4]).vanish()
    fault = wait_for(lambda: rig.arm.faults, what='fault')[0]
    assert fault.kind == 'heartbeat_lost' and 'j2n6s300_joint_5 (node 5 on b-' in fault.device
    first_bus = [rig.drive(j) for j in ARM_JOINTS[:3]]
    wait_for(lambda: all(d.state is PowerState.QUICK_STOP_ACTIVE for d in first_bus),
             what='hold on the healthy bus')
    # The healthy bus keeps cycling (feedback continues) with the quick-stop controlword.
    syncs = first_bus[0].sync_count
    wait_for(lambda: first_bus[0].sync_count > syncs + 3, what='SYNC on the healthy bus')
    assert first_bus[0].controlword == 0x0002
    frozen = rig.drive(ARM_JOINTS[3]).sync_count
    time.sleep(0.05)
    assert rig.drive(ARM_JOINTS[3]).sync_count == frozen   # faulted bus silent


def test_drive_fault_is_reported_with_emcy_and_reset(rig_factory):
    rig = rig_factory()
    rig.arm.start()
    rig.drive(ARM_JOINTS[4]).inject_fault(0x2310)
    fault = wait_for(lambda: rig.arm.faults, what='drive fault')[0]
    assert fault.kind == 'drive_fault' and 'node 5' in fault.device
    assert '0x2310' in fault.detail
    assert rig.drive(ARM_JOINTS[4]).state is PowerState.FAULT
    rig.arm.reset()            # fault reset: rising edge of controlword bit 7
    assert all(d.state is PowerState.OPERATION_ENABLED for d in rig.drives())


def test_bus_off_error_frame_is_a_bus_fault(rig_factory):
    rig = rig_factory()
    rig.arm.start()
    rig.emulated[0].send_error_frame('bus_off')
    fault = wait_for(lambda: rig.arm.faults, what='bus fault')[0]
    assert fault.kind == 'bus_off' and fault.device == f'bus {rig.config.buses[0].channel}'
    with pytest.raises(BusFaultError, match='bus_off'):
        rig.arm.write([0.0] * 6)


class _StatefulVirtualBus(VirtualBus):
    """A virtual bus whose controller state a test can set (as pcan/kvaser report it)."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._test_state = can.BusState.ACTIVE

    @property
    def state(self) -> can.BusState:
        return self._test_state

    @state.setter
    def state(self, value: can.BusState) -> None:
        self._test_state = value


def test_error_passive_state_is_a_bus_fault(rig_factory):
    opened = []

    def factory(interface, bus_config):
        bus = _StatefulVirtualBus(channel=bus_config.channel)
        opened.append(bus)
        return bus

    rig = rig_factory(bus_factory=factory)
    rig.arm.start()
    opened[0].state = can.BusState.PASSIVE
    fault = wait_for(lambda: rig.arm.faults, what='error passive')[0]
    assert fault.kind == 'error_passive' and fault.device.startswith('bus arm-')
    wait_for(lambda: all(d.state is PowerState.QUICK_STOP_ACTIVE for d in rig.drives()),
             what='quick stop')


def test_bring_up_refuses_wrong_drives(rig_factory):
    rig = rig_factory(drive_kwargs={ARM_JOINTS[1]: {'rated': 10.0}})
    with pytest.raises(ConfigError, match=r'0x6076 = 10000 mNm'):
        rig.arm.open()
    rig = rig_factory(drive_kwargs={ARM_JOINTS[3]: {'supported_modes': 1 << 8}})
    with pytest.raises(BusFaultError, match='cyclic synchronous torque') as info:
        rig.arm.open()
    assert 'node 4' in info.value.device
    rig = rig_factory(sdo_timeout_s=0.05)
    rig.drive(ARM_JOINTS[5]).vanish()
    with pytest.raises(BusFaultError, match='SDO') as info:
        rig.arm.open()
    assert 'j2n6s300_joint_6' in info.value.device


def test_stop_leaves_drives_in_quick_stop(rig_factory):
    rig = rig_factory()
    rig.arm.start()
    rig.arm.stop()
    wait_for(lambda: all(d.state is PowerState.QUICK_STOP_ACTIVE for d in rig.drives()),
             what='quick stop after stop()')


def test_statistics_count_cycles(rig_factory):
    rig = rig_factory()
    rig.enable_by_hand()
    for _ in range(5):
        rig.step_and_wait()
    stats = rig.arm.stats()
    assert stats.feedback_complete >= 4
    assert stats.sync_intervals_s.shape == (stats.cycles - 1,)
    assert 0.0 < stats.feedback_fraction <= 1.0


def test_failure_inside_the_cycle_thread_ends_in_safe_mode(rig_factory, monkeypatch):
    rig = rig_factory()
    rig.arm.start()

    def broken(link, command):
        raise RuntimeError('encoder bug')

    monkeypatch.setattr(rig.arm, '_send_rpdos', broken)
    fault = wait_for(lambda: rig.arm.faults, what='internal fault')[0]
    assert fault.kind == 'internal_error' and 'encoder bug' in fault.detail
    wait_for(lambda: all(d.state is PowerState.QUICK_STOP_ACTIVE for d in rig.drives()),
             what='quick stop')


def test_missing_feedback_with_live_heartbeat_is_a_fault(rig_factory):
    rig = rig_factory()
    rig.arm.start()
    rig.drive(ARM_JOINTS[1]).mute_tpdos()
    fault = wait_for(lambda: rig.arm.faults, what='feedback fault')[0]
    assert fault.kind == 'feedback_lost' and 'node 2' in fault.device
    wait_for(lambda: all(d.state is PowerState.QUICK_STOP_ACTIVE for d in rig.drives()),
             what='quick stop')
