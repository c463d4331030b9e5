"""The real pysoem master against eight emulated CiA 402 slaves on a veth pair in a netns.

Each test builds its own namespace and emulator process (see ethercat_emulator.py);
the tests skip where that is not possible (not root, no iproute2). The
emulated drives advance one nominal cycle per process-data frame, so these
tests exchange frames back to back without pacing and do not depend on timing.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rover_wbc.exceptions import BusFaultError, InfeasibleError, NonFiniteError, ShapeError
from rover_wbc.hardware.ethercat import EtherCatMaster, WheelMode
from rover_wbc.names import DRIVE_JOINTS, STEER_JOINTS

OE = 0x0037          # emulated statusword bits of OPERATION ENABLED (voltage enabled set)
AL_OP = 0x08


@pytest.fixture
def make_master(ethercat_bus_factory, ethercat_emulated_config):
    """``make(config=None, overrides=None, specs=None) -> (master, bus)``; masters closed after."""
    from ethercat_emulator import specs_from_config

    masters = []

    def make(config=None, overrides=None, specs=None, open_=True):
        cfg = config or ethercat_emulated_config
        bus = ethercat_bus_factory(specs if specs is not None else
                                   specs_from_config(cfg, overrides))
        m = EtherCatMaster(cfg.with_interface(bus.interface))
        masters.append(m)
        if open_:
            m.open()
        return m, bus

    yield make
    for m in masters:
        m.close()


def run(master, n, steer=None, mode=None, wheels=None):
    """Exchange ``n`` cycles, writing the same command each cycle if given; return last states."""
    st = None
    for _ in range(n):
        st = master.read()
        if steer is not None and st.fault is None:
            master.write(steer, mode, wheels)
    return st


def test_bring_up_to_op_with_every_drive_enabled(make_master):
    m, bus = make_master()
    st = m.read()
    assert m.last_states is st
    assert st.fault is None and st.enabled and st.wkc_ok
    assert st.wkc == m.expected_wkc == 3 * 8      # LRW: 2 per output + 1 per input slave
    assert st.names == STEER_JOINTS + DRIVE_JOINTS
    assert st.wheel_mode is WheelMode.TORQUE
    for d in st.drives:
        assert d.power_state.name == 'OPERATION_ENABLED', d
        assert d.mode_display == (8 if d.name in STEER_JOINTS else 10)
    emu = bus.status()
    for name, s in emu.items():
        assert s['al_status'] == AL_OP, name
        assert s['state'] == OE, name
    # Distributed clocks: offered by the emulated ESCs, so SYNC0 runs at the cycle period.
    assert m.dc_active is True
    for name in ('steer_fl', 'drive_rr'):
        assert bus.command('read_reg', slave=name, address=0x0981, size=1)['value'] == 3
        assert bus.command('read_reg', slave=name, address=0x09A0, size=4)['value'] == \
            round(m.config.cycle_period_s * 1e9)


def test_startup_sdos_reach_every_drive(make_master, ethercat_emulated_config):
    m, bus = make_master()
    for s in ethercat_emulated_config.slaves:
        reply = bus.command('read_sdo', slave=s.name, index=0x60C2, subindex=2)
        assert reply['value'] == -3
        assert [tuple(w) for w in reply['writes']] == [
            (sdo.index, sdo.subindex, sdo.value) for sdo in s.startup_sdos]


def test_minimal_slaves_without_dc_or_coe(make_master, ethercat_emulated_config):
    from ethercat_emulator import specs_from_config

    specs = specs_from_config(ethercat_emulated_config, dc=False, coe=False)
    # Start-up SDOs need a mailbox: refused, naming the first slave on the bus.
    m, _ = make_master(specs=specs, open_=False)
    with pytest.raises(BusFaultError, match='start-up SDO 0x6072:0') as exc:
        m.open()
    assert exc.value.device == 'steer_fl'
    # Without them the PDO mapping comes from the SII and the cycle runs free.
    no_sdo = dataclasses.replace(ethercat_emulated_config, slaves=tuple(
        dataclasses.replace(s, startup_sdos=()) for s in ethercat_emulated_config.slaves))
    m, bus = make_master(config=no_sdo, specs=specs)
    assert m.dc_active is False
    st = run(m, 20, np.zeros(4), 'torque', np.full(4, 0.5))
    assert st.enabled and st.wkc_ok and st.fault is None
    np.testing.assert_allclose(st.effort[4:], 0.5, atol=0.006)
    assert bus.command('read_reg', slave='steer_fl', address=0x0981, size=1)['value'] == 0


def test_slaves_addressed_by_alias(make_master, ethercat_emulated_config):
    from ethercat_emulator import specs_from_config

    # Aliases in reverse line order, so that alias and position disagree.
    aliased = dataclasses.replace(ethercat_emulated_config, slaves=tuple(
        dataclasses.replace(s, position=None, alias=0x200 + 9 - s.position)
        for s in ethercat_emulated_config.slaves))
    specs = specs_from_config(ethercat_emulated_config)
    for spec in specs:
        spec['alias'] = aliased.slave(spec['name']).alias
    m, bus = make_master(config=aliased, specs=specs)
    st = run(m, 60, [0.04, 0.0, 0.0, -0.03], 'torque', [0.5, 0.0, 0.0, -1.0])
    assert st.fault is None
    emu = bus.status()
    cpr = aliased.slave('steer_fl').scaling.counts_per_rad
    assert emu['steer_fl']['position'] / cpr == pytest.approx(0.04, abs=1e-4)
    assert emu['steer_rr']['position'] / cpr == pytest.approx(-0.03, abs=1e-4)
    assert emu['drive_rr']['torque'] == pytest.approx(-200, abs=1)
    assert emu['drive_fr']['torque'] == pytest.approx(0, abs=1)


def test_missing_interface_is_named(ethercat_emulated_config):
    m = EtherCatMaster(ethercat_emulated_config.with_interface('nosuchnic0'))
    with pytest.raises(BusFaultError) as exc:
        m.open()
    assert exc.value.device == 'nosuchnic0'
    with pytest.raises(BusFaultError):
        m.read()
    with pytest.raises(BusFaultError, match='not operational'):
        m.write(np.zeros(4), 'torque', np.zeros(4))


def test_cyclic_exchange_scales_si_both_ways(make_master, ethercat_emulated_config):
    m, bus = make_master()
    steer = np.array([0.10, -0.08, 0.05, -0.02])
    torque = np.array([1.0, -0.5, 0.25, 2.0])
    st = run(m, 150, steer, WheelMode.TORQUE, torque)
    np.testing.assert_allclose(st.steer_positions, steer, atol=1e-5)
    np.testing.assert_allclose(st.effort[4:], torque, atol=0.006)   # one per mille of 5 Nm
    emu = bus.status()
    for k, name in enumerate(st.names):
        sc = ethercat_emulated_config.slave(name).scaling
        # The master's SI value is the emulated drive's count value, scaled (the emulated
        # drive has moved on by one cycle since it sent the value the master read).
        tol = (2 + abs(emu[name]['velocity']) * 1.5e-3) / sc.counts_per_rad
        assert st.position[k] == pytest.approx(emu[name]['position'] / sc.counts_per_rad,
                                               abs=tol)
        if name in DRIVE_JOINTS:
            assert np.sign(st.velocity[k]) == np.sign(torque[k - 4])


def test_wheel_mode_switch_only_at_standstill(make_master):
    m, bus = make_master()
    steer = np.zeros(4)
    st = run(m, 1, steer, 'velocity', np.zeros(4))
    report = m.write(steer, 'velocity', np.full(4, 2.0))
    assert report.mode_switch_pending
    st = run(m, 5)
    assert not st.mode_switch_pending and st.wheel_mode is WheelMode.VELOCITY
    assert all(bus.status()[n]['mode'] == 9 for n in DRIVE_JOINTS)
    st = run(m, 100, steer, 'velocity', np.array([2.0, 2.0, -1.0, 0.5]))
    np.testing.assert_allclose(st.wheel_velocities, [2.0, 2.0, -1.0, 0.5], atol=1e-3)
    with pytest.raises(InfeasibleError, match='wheels turn'):
        m.write(steer, 'torque', np.zeros(4))
    st = run(m, 150, steer, 'velocity', np.zeros(4))
    report = m.write(steer, WheelMode.TORQUE, np.zeros(4))
    assert report.mode_switch_pending
    st = run(m, 5)
    assert st.wheel_mode is WheelMode.TORQUE and not st.mode_switch_pending
    assert all(bus.status()[n]['mode'] == 10 for n in DRIVE_JOINTS)


def test_mode_not_displayed_in_time_is_a_fault_naming_the_drive(make_master):
    m, bus = make_master(overrides={'drive_fr': {'supported_modes': [8, 10]}})
    run(m, 2, np.zeros(4), 'torque', np.zeros(4))
    assert m.write(np.zeros(4), 'velocity', np.zeros(4)).mode_switch_pending
    st = m.read()
    n = 0
    while st.fault is None and n < 100000:
        n += 1
        st = m.read()
    assert st.fault.device == 'drive_fr'
    assert 'did not switch to mode 9' in st.fault.reason
    assert all(bus.status()[w]['mode'] == 9 for w in ('drive_fl', 'drive_rl', 'drive_rr'))


def test_drive_fault_is_named_stops_commands_and_reset_recovers(make_master):
    m, bus = make_master()
    steer = np.array([0.05, 0.05, 0.05, 0.05])
    run(m, 20, steer, 'torque', np.full(4, 1.0))
    bus.command('inject_fault', slave='drive_rl', code=0x7305, persistent=True)
    cycles = 0
    st = m.read()
    while st.fault is None and cycles < 10:
        cycles += 1
        st = m.read()
    assert cycles <= 1       # the statusword with the fault arrives in the next frame
    assert st.fault.device == 'drive_rl'
    assert '0x7305' in st.fault.reason
    with pytest.raises(BusFaultError) as exc:
        m.write(steer, 'torque', np.full(4, 1.0))
    assert exc.value.device == 'drive_rl'
    run(m, 2)
    bus.command('mark')      # from now on count any moving steering / non-zero wheel target
    run(m, 50)
    emu = bus.status()
    for name, s in emu.items():
        assert s['log']['enabled_targets_after_mark'] == 0, name
    assert emu['drive_rl']['state'] == 0x0008     # FAULT, no reset without being asked
    # The cause persists: the reset fails and names the drive; the bus stays in fault.
    with pytest.raises(BusFaultError) as exc:
        m.reset_fault(timeout_s=0.3)
    assert exc.value.device == 'drive_rl'
    assert m.fault is not None
    bus.command('clear_fault_cause', slave='drive_rl')
    m.reset_fault()
    st = run(m, 30, steer, 'torque', np.full(4, 0.5))
    assert st.fault is None and st.enabled
    assert all(s['state'] == OE for s in bus.status().values())
    np.testing.assert_allclose(st.effort[4:], 0.5, atol=0.006)


def test_vanishing_slave_reaches_safe_state_within_wkc_error_cycles(make_master):
    m, bus = make_master()
    limit_cycles = m.config.wkc_error_cycles
    steer = np.array([0.02, 0.0, 0.0, 0.0])
    run(m, 10, steer, 'torque', np.full(4, 1.0))
    bus.command('drop', slave='drive_fr')
    seen = []
    for _ in range(limit_cycles + 5):
        st = m.read()
        seen.append(st)
        if st.fault is not None:
            break
    assert len(seen) == limit_cycles        # fault declared in the N-th wrong cycle, not later
    assert all(not s.wkc_ok for s in seen)
    assert seen[0].wkc == m.expected_wkc - 3
    assert st.fault.device == 'drive_fr'
    assert 'working counter' in st.fault.reason
    with pytest.raises(BusFaultError):
        m.write(steer, 'torque', np.full(4, 1.0))
    run(m, 2)
    bus.command('mark')
    run(m, 30)
    emu = bus.status()
    for name, s in emu.items():
        if name != 'drive_fr':
            assert s['log']['enabled_targets_after_mark'] == 0, name
            assert s['state'] == OE, name          # the others hold (steering) / zero (wheels)
    with pytest.raises(BusFaultError) as exc:
        m.reset_fault(timeout_s=0.5)
    assert exc.value.device == 'drive_fr'
    bus.command('restore', slave='drive_fr')   # back, with its SM watchdog expired
    m.reset_fault()
    st = run(m, 20, steer, 'torque', np.full(4, 0.5))
    assert st.fault is None and st.enabled and st.wkc_ok
    assert all(s['al_status'] == AL_OP for s in bus.status().values())


def test_slave_leaving_op_while_answering_is_caught_by_the_al_check(make_master):
    from rover_wbc.hardware.ethercat.master import AL_CHECK_CYCLES

    m, bus = make_master()
    run(m, 5, np.zeros(4), 'torque', np.zeros(4))
    # The working counter stays right and the drive does not report a fault.
    bus.command('al_error', slave='steer_rl', state=0x04, code=0x001A, drive_reacts=False)
    n = 0
    st = m.read()
    while st.fault is None and n <= AL_CHECK_CYCLES + 1:
        assert st.wkc_ok
        n += 1
        st = m.read()
    assert n <= AL_CHECK_CYCLES
    assert st.fault.device == 'steer_rl'
    assert 'SAFE-OP + ERROR' in st.fault.reason and '0x001a' in st.fault.reason
    m.reset_fault()      # acknowledges the AL error and takes the slave back to OP
    st = run(m, 5, np.zeros(4), 'torque', np.zeros(4))
    assert st.fault is None and st.enabled
    assert bus.status()['steer_rl']['al_status'] == AL_OP


def test_limits_are_enforced_before_writing(make_master, ethercat_emulated_config):
    narrow = dataclasses.replace(ethercat_emulated_config, slaves=tuple(
        dataclasses.replace(s, limits=dataclasses.replace(
            s.limits, position_min_rad=-0.04, position_max_rad=0.03))
        if s.name in STEER_JOINTS else s for s in ethercat_emulated_config.slaves))
    m, bus = make_master(config=narrow)
    bus.command('reset_log')
    steer = [10.0, -10.0, 0.02, 1e3]
    # Velocity mode first (the wheels stop quickly in it), then torque mode.
    run(m, 10, np.zeros(4), 'velocity', np.zeros(4))
    report = m.write(steer, 'velocity', [1e3, -1e3, 5.0, -1e3])
    # steer_rl's 0.02 rad is in range but more than one cycle's step at the rate limit.
    assert set(report.clamped) == {'steer_fl', 'steer_fr', 'steer_rl', 'steer_rr', 'drive_fl',
                                   'drive_fr', 'drive_rr'}
    st = run(m, 80, steer, 'velocity', [1e3, -1e3, 5.0, -1e3])
    np.testing.assert_allclose(st.steer_positions, [0.03, -0.04, 0.02, 0.03], atol=1e-5)
    np.testing.assert_allclose(st.wheel_velocities, [6.0, -6.0, 5.0, -6.0], atol=0.01)
    for bad in ([np.nan, 0, 0, 0], [0, 0, 0]):
        with pytest.raises((NonFiniteError, ShapeError)):
            m.write(bad, 'velocity', np.zeros(4))
    with pytest.raises(NonFiniteError):
        m.write(np.zeros(4), 'velocity', [0.0, math.inf, 0.0, 0.0])
    run(m, 150, steer, 'velocity', np.zeros(4))
    st = run(m, 20, steer, 'torque', [100.0, -100.0, 4.0, -7.5])
    np.testing.assert_allclose(st.effort[4:], [5.0, -5.0, 4.0, -5.0], atol=0.006)
    # Torque mode does not drive a wheel beyond its velocity limit (by more than the few
    # cycles of acceleration between the cut-off and the drive's reaction).
    st = run(m, 200, steer, 'torque', [100.0, -100.0, 4.0, -7.5])
    assert np.all(np.abs(st.wheel_velocities) <= 6.0 + 0.3)
    emu = bus.status()
    for name in STEER_JOINTS:
        c = narrow.slave(name)
        lg = emu[name]['log']
        lo = c.scaling.position_to_counts(c.limits.position_min_rad)
        hi = c.scaling.position_to_counts(c.limits.position_max_rad)
        assert lo <= lg['target_position_min'] and lg['target_position_max'] <= hi, name
        assert lg['max_position_step'] <= (c.limits.velocity_max_rad_s * narrow.cycle_period_s
                                           * c.scaling.counts_per_rad), name
    for name in DRIVE_JOINTS:
        c = narrow.slave(name)
        lg = emu[name]['log']
        assert 0 < lg['target_torque_absmax'] <= c.limits.torque_max_nm * 1000 / 5.0, name
        assert 0 < lg['target_velocity_absmax'] <= (c.limits.velocity_max_rad_s
                                                    * c.scaling.counts_per_rad), name


def test_quick_stop_holds_steering_and_zeroes_wheels_until_resume(make_master):
    m, bus = make_master()
    run(m, 60, [0.05, 0.05, -0.05, 0.0], 'torque', np.full(4, 1.5))
    held = m.read().steer_positions.copy()
    m.quick_stop()
    run(m, 2)
    bus.command('mark')
    report = m.write([0.2, 0.2, 0.2, 0.2], 'torque', np.full(4, 1.5))
    assert not report.applied
    st = run(m, 40, [0.2, 0.2, 0.2, 0.2], 'torque', np.full(4, 1.5))
    assert st.quick_stop and st.enabled and st.fault is None
    np.testing.assert_allclose(st.steer_positions, held, atol=1e-6)
    np.testing.assert_allclose(st.effort[4:], 0.0, atol=0.006)
    assert all(s['log']['enabled_targets_after_mark'] == 0 for s in bus.status().values())
    m.resume()
    st = run(m, 30, [0.07, 0.07, 0.07, 0.07], 'torque', np.full(4, 0.5))
    assert not st.quick_stop
    np.testing.assert_allclose(st.effort[4:], 0.5, atol=0.006)


def test_drive_found_in_fault_at_bring_up_is_reset(make_master):
    m, bus = make_master(open_=False)
    bus.command('inject_fault', slave='steer_fr', code=0x2310)
    m.open()
    st = m.read()
    assert st.enabled and st.fault is None
    assert bus.status()['steer_fr']['state'] == OE
    # A persistent fault makes the bring-up fail, naming the drive.
    m.close()
    bus.command('inject_fault', slave='drive_rl', code=0x2310, persistent=True)
    with pytest.raises(BusFaultError, match='OPERATION ENABLED not reached') as exc:
        m.open()
    assert exc.value.device == 'drive_rl'


def test_wrong_identity_is_refused_naming_the_slave(make_master):
    m, _ = make_master(overrides={'steer_rr': {'product_code': 0x12345678}}, open_=False)
    with pytest.raises(BusFaultError, match='product 0x12345678') as exc:
        m.open()
    assert exc.value.device == 'steer_rr'


def test_missing_slave_and_wrong_pdo_map_are_refused(make_master, ethercat_emulated_config):
    from ethercat_emulator import specs_from_config

    specs = specs_from_config(ethercat_emulated_config)
    m, _ = make_master(specs=[], open_=False)
    with pytest.raises(BusFaultError, match='no EtherCAT slave answered') as exc:
        m.open()
    assert exc.value.device == m.config.interface
    m, _ = make_master(specs=specs[:7], open_=False)
    with pytest.raises(BusFaultError, match='found 7 slaves'):
        m.open()
    tx = [e for e in specs[3]['tx'] if e['name'] != 'error_code']
    # Another revision, or SOEM reuses the previous identical slave's mapping.
    specs[3] = dict(specs[3], tx=tx, revision=0x00020000)
    m, _ = make_master(specs=specs, open_=False)
    with pytest.raises(BusFaultError, match='PDO map mismatch') as exc:
        m.open()
    assert exc.value.device == specs[3]['name']


def test_pdo_entries_checked_through_coe(make_master, ethercat_emulated_config):
    from ethercat_emulator import specs_from_config

    specs = specs_from_config(ethercat_emulated_config)
    # Same sizes, but target position and target velocity swapped on one drive.
    rx = [dict(e) for e in specs[5]['rx']]
    for e in rx:
        if e['name'] in ('target_position', 'target_velocity'):
            e['offset'] = 7 if e['name'] == 'target_position' else 3
    specs[5] = dict(specs[5], rx=rx)
    m, _ = make_master(specs=specs, open_=False)
    with pytest.raises(BusFaultError, match='PDO map mismatch in the RxPDO') as exc:
        m.open()
    assert exc.value.device == specs[5]['name']
    assert '0x607a:0 (32 bit) at byte 7' in str(exc.value)
