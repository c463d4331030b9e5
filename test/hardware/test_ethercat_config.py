"""Validation of the EtherCAT bus configuration and the per-drive scaling and limits (no bus)."""

from __future__ import annotations

import copy
import math
import struct

from hypothesis import given
from hypothesis import strategies as st
import numpy as np
import pytest
import yaml

from rover_wbc.exceptions import ConfigError
from rover_wbc.hardware.cia402 import ModeOfOperation
from rover_wbc.hardware.ethercat.bus_config import (
    BusConfig,
    Scaling,
    default_config_path,
    load_bus_config,
)
from rover_wbc.hardware.ethercat.drive_channel import DriveChannel
from rover_wbc.names import DRIVE_JOINTS, STEER_JOINTS


@pytest.fixture(scope='module')
def raw():
    with open(default_config_path()) as f:
        return yaml.safe_load(f)


def _load(d):
    return BusConfig.from_dict(d)


def test_repository_config_loads(raw):
    cfg = load_bus_config(default_config_path())
    assert cfg.cycle_period_s == 0.001
    assert tuple(s.name for s in cfg.steering) == STEER_JOINTS
    assert tuple(s.name for s in cfg.wheels) == DRIVE_JOINTS
    assert all(s.mode is ModeOfOperation.CSP for s in cfg.steering)
    assert all(s.mode in (ModeOfOperation.CST, ModeOfOperation.CSV) for s in cfg.wheels)
    assert sorted(s.position for s in cfg.slaves) == list(range(1, 9))
    s = cfg.slave('steer_fl')
    assert s.scaling.gear_ratio == 100.0 and s.scaling.rated_torque_nm == 5.0
    assert s.rx.size == 13 and s.tx.size == 15
    assert s.rx.entry('target_torque').offset == 11
    assert len(s.startup_sdos) == 3
    assert _load(raw) == cfg


def _mutated(raw, path, value, delete=False):
    d = copy.deepcopy(raw)
    node = d
    for k in path[:-1]:
        node = node[k]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


@pytest.mark.parametrize('path,value,match', [
    (('interface',), 'a' * 16, 'interface'),
    (('interface',), '', 'interface'),
    (('cycle_period_s',), 0.0, 'cycle_period_s'),
    (('cycle_period_s',), 1.0, 'outside'),
    (('distributed_clocks',), 'yes', 'true or false'),
    (('wkc_error_cycles',), 0, 'wkc_error_cycles'),
    (('bogus_key',), 1, 'unknown key'),
    (('slaves', 0, 'name'), 'steer_xx', 'neither a steering joint'),
    (('slaves', 2, 'name'), 'steer_fl', 'exactly one slave per joint'),
    (('slaves', 1, 'position'), 1, 'duplicate bus positions'),
    (('slaves', 1, 'position'), 9, 'beyond'),
    (('slaves', 0, 'alias'), 0x100, 'exactly one of position'),
    (('slaves', 0, 'vendor_id'), -1, 'vendor_id'),
    (('slaves', 0, 'product_code'), 2**32, 'product_code'),
    (('slaves', 0, 'mode'), 'cst', 'steering drives run in csp'),
    (('slaves', 1, 'mode'), 'csp', 'wheel drives run in cst or csv'),
    (('slaves', 1, 'mode'), 'pp', 'expected one of'),
    (('slaves', 0, 'scaling', 'gear_ratio'), -100.0, 'positive'),
    (('slaves', 0, 'scaling', 'rated_torque_nm'), float('nan'), 'finite'),
    (('slaves', 0, 'scaling', 'direction'), 2, 'direction'),
    (('slaves', 0, 'limits', 'position_min_rad'), 3.0, 'must be below'),
    (('slaves', 0, 'limits', 'velocity_max_rad_s'), 0.0, 'positive'),
    (('slaves', 0, 'limits', 'torque_max_nm'), 200.0, 'exceeds the int16'),
    (('slaves', 1, 'limits', 'position_min_rad'), -1.0, 'continuous'),
    (('slaves', 0, 'startup_sdos', 0, 'value'), 70000, 'value'),
    (('slaves', 0, 'startup_sdos', 0, 'type'), 'float', 'unknown type'),
    (('slaves', 0, 'pdo', 'rx', 0, 'index'), 0x6041, 'must map object'),
    (('slaves', 0, 'pdo', 'rx', 0, 'type'), 'int16', 'must be uint16'),
    (('slaves', 0, 'pdo', 'rx', 1, 'offset'), 1, 'overlap'),
    (('slaves', 0, 'pdo', 'tx', 0, 'name'), 'status', 'unknown entry'),
    (('slaves', 0, 'pdo', 'tx', 1, 'name'), 'statusword', 'duplicate entry'),
])
def test_invalid_values_are_refused_with_a_message(raw, path, value, match):
    d = _mutated(raw, path, value)
    with pytest.raises(ConfigError, match=match):
        _load(d)


@pytest.mark.parametrize('path,match', [
    (('slaves', 0, 'limits', 'position_max_rad'), 'need position_min_rad'),
    (('slaves', 0, 'vendor_id'), 'missing key'),
    (('interface',), 'missing key'),
])
def test_missing_values_are_refused(raw, path, match):
    with pytest.raises(ConfigError, match=match):
        _load(_mutated(raw, path, None, delete=True))


def test_missing_pdo_entry_is_refused(raw):
    d = copy.deepcopy(raw)
    d['slaves'][2]['pdo'] = copy.deepcopy(d['slaves'][2]['pdo'])
    d['slaves'][2]['pdo']['tx'] = [e for e in d['slaves'][2]['pdo']['tx']
                                   if e['name'] != 'velocity_actual']
    with pytest.raises(ConfigError, match='slave steer_fr.pdo.tx: missing entries'):
        _load(d)


def test_unreadable_files_raise_config_error(tmp_path):
    with pytest.raises(ConfigError, match='cannot read'):
        load_bus_config(tmp_path / 'nope.yaml')
    p = tmp_path / 'bad.yaml'
    p.write_text('interface: [unclosed')
    with pytest.raises(ConfigError, match='not valid YAML'):
        load_bus_config(p)
    p.write_text('- just a list')
    with pytest.raises(ConfigError, match='expected a mapping'):
        load_bus_config(p)


def test_alias_addressing_is_accepted(raw):
    d = copy.deepcopy(raw)
    for k, s in enumerate(d['slaves']):
        del s['position']
        s['alias'] = 0x100 + k
    cfg = _load(d)
    assert cfg.slave('drive_rr').alias == 0x107 and cfg.slave('drive_rr').position is None


def test_with_interface_validates_the_name(ethercat_config):
    assert ethercat_config.with_interface('enp3s0').interface == 'enp3s0'
    for bad in ('', 'x' * 16, 'a b', None):
        with pytest.raises(ConfigError, match='network interface name'):
            ethercat_config.with_interface(bad)


@given(cpr=st.integers(1, 2**20), gear=st.floats(1.0, 200.0), direction=st.sampled_from([1, -1]),
       offset=st.floats(-3.0, 3.0), q=st.floats(-3.0, 3.0))
def test_position_scaling_round_trips_within_one_count(cpr, gear, direction, offset, q):
    sc = Scaling(counts_per_rev=cpr, gear_ratio=gear, rated_torque_nm=5.0, direction=direction,
                 position_offset_rad=offset)
    back = sc.counts_to_position(sc.position_to_counts(q))
    assert abs(back - q) <= 0.5 / sc.counts_per_rad + 1e-12


def test_scaling_round_trip():
    sc = Scaling(counts_per_rev=524288, gear_ratio=100.0, rated_torque_nm=5.0, direction=-1,
                 position_offset_rad=0.25)
    for q in np.linspace(-3.0, 3.0, 13):
        assert sc.counts_to_position(sc.position_to_counts(q)) == pytest.approx(q, abs=1e-7)
    assert sc.counts_per_rad == pytest.approx(524288 * 100 / (2 * math.pi))
    assert sc.velocity_to_counts(1.0) == -round(sc.counts_per_rad)
    assert sc.torque_to_permille(2.5) == -500
    assert sc.permille_to_torque(-500) == pytest.approx(2.5)


def test_drive_channel_scaling_and_limits(ethercat_config):
    steer = DriveChannel(ethercat_config.slave('steer_fl'), ethercat_config.cycle_period_s)
    lim = steer.config.limits
    sc = steer.config.scaling
    # Rate limit: one cycle moves at most velocity_max * period.
    assert steer.set_position(1.0)
    assert steer.target_position_counts == math.floor(lim.velocity_max_rad_s * 0.001
                                                      * sc.counts_per_rad)
    steer.target_position_counts = sc.position_to_counts(lim.position_max_rad)
    assert steer.set_position(10.0)
    assert steer.target_position_counts == sc.position_to_counts(lim.position_max_rad)
    assert not steer.set_position(lim.position_max_rad - 1e-4)
    wheel = DriveChannel(ethercat_config.slave('drive_fl'), ethercat_config.cycle_period_s)
    wl = wheel.config.limits
    assert wheel.set_torque(-100.0)
    assert wheel.target_torque_permille == -round(wl.torque_max_nm * 1000 / 5.0)
    assert not wheel.set_torque(1.25) and wheel.target_torque_permille == 250
    assert wheel.set_velocity(1e9)
    assert wheel.target_velocity_counts <= wl.velocity_max_rad_s * sc.counts_per_rad
    # Pack / unpack with the configured layout.
    wheel.controlword = 0x000F
    image = wheel.pack()
    cw, mode, tp, tv, tt = struct.unpack('<HbiihH'[:6], image)
    assert (cw, mode, tv, tt) == (0x000F, 10, wheel.target_velocity_counts, 0)
    assert len(image) == wheel.rx_size


def test_wheel_position_unwraps_across_int32(ethercat_config):
    wheel = DriveChannel(ethercat_config.slave('drive_rl'), ethercat_config.cycle_period_s)
    fmt = '<HbiihH'
    raw = 2**31 - 1000
    wheel.unpack(struct.pack(fmt, 0x0237, 9, raw, 0, 0, 0))
    p0 = wheel.position_rad
    wheel.unpack(struct.pack(fmt, 0x0237, 9, -(2**31) + 1000, 0, 0, 0))   # wrapped by +2000
    assert wheel.position_rad - p0 == pytest.approx(
        2000 / wheel.config.scaling.counts_per_rad)
