"""Bus-load arithmetic and the configuration-time refusal of overloaded arm buses."""

from __future__ import annotations

import re

from can_emulator import arm_config_data as _data
from hypothesis import given
from hypothesis import strategies as st
import pytest

from rover_wbc.exceptions import ConfigError
from rover_wbc.hardware.can_arm import ArmBusConfig, CanBusConfig, classic_frame_bits
from rover_wbc.hardware.can_arm import protocol as p
from rover_wbc.hardware.can_arm.bus_load import (
    JOINT_CYCLE_BITS,
    SYNC_BITS,
    bus_load,
    cyclic_load,
    fd_frame_time_s,
    max_rate_hz,
)
from rover_wbc.names import ARM_JOINTS


def test_worst_case_frame_lengths():
    assert classic_frame_bits(8) == 135
    assert classic_frame_bits(0) == 55 == SYNC_BITS
    assert classic_frame_bits(4) == 95
    assert classic_frame_bits(6) == 115
    assert JOINT_CYCLE_BITS == 95 + 115 + 115
    with pytest.raises(ConfigError):
        classic_frame_bits(9)


def test_reference_figures_of_the_issue():
    # Six joints, one 8-byte command and one 8-byte feedback frame each, plus SYNC, at 1 kHz
    # on one 1 Mbit/s classic bus: 167 %; at the 70 % limit at most 418 Hz.
    bits = 12 * classic_frame_bits(8) + SYNC_BITS
    assert cyclic_load(bits, 1000.0, 1e6) == pytest.approx(1.675)
    assert round(max_rate_hz(bits, 1e6, 0.7)) == 418
    # Two buses of three joints: 86.5 % at 1 kHz, 809 Hz at 70 %.
    bits = 6 * classic_frame_bits(8) + SYNC_BITS
    assert cyclic_load(bits, 1000.0, 1e6) == pytest.approx(0.865)
    assert round(max_rate_hz(bits, 1e6, 0.7)) == 809


def test_fd_frames_are_shorter_than_classic_ones():
    assert fd_frame_time_s(8, 1e6, 5e6) < classic_frame_bits(8) / 1e6
    assert fd_frame_time_s(12, 1e6, 5e6) == fd_frame_time_s(9, 1e6, 5e6)  # next FD length
    with pytest.raises(ConfigError):
        fd_frame_time_s(65, 1e6, 5e6)


def test_one_bus_at_1khz_is_refused_with_arithmetic_and_alternatives():
    data = _data()
    data['arm_rate_hz'] = 1000.0
    with pytest.raises(ConfigError) as info:
        ArmBusConfig.from_dict(data)
    text = str(info.value)
    # 6 x 325 + 55 = 2005 bits per cycle; heartbeats 7 x 65 bits at 100 Hz = 45500 bit/s.
    assert '2005 bits/cycle x 1000 Hz' in text
    assert '45500 bit/s' in text
    assert '205.1 %' in text
    assert 'at most 326 Hz' in text
    assert '2 classic 1000000 bit/s buses of at most 3 joints: 105.6 %' in text
    assert 'fits up to 654 Hz' in text
    assert 'CAN FD' in text
    assert re.search(r'one 24-byte command frame .*: \d+\.\d %', text)


def test_two_buses_fit_up_to_their_rate():
    data = _data()
    data['buses'] = [
        {'channel': 'can0', 'bitrate': 1_000_000, 'joints': list(ARM_JOINTS[:3])},
        {'channel': 'can1', 'bitrate': 1_000_000, 'joints': list(ARM_JOINTS[3:])},
    ]
    data['arm_rate_hz'] = 650.0
    config = ArmBusConfig.from_dict(data)
    assert [load.load for load in config.loads] == pytest.approx([0.6955, 0.6955])
    with pytest.raises(ConfigError, match='654 Hz'):
        config.replace(arm_rate_hz=660.0)


def test_load_limit_is_configurable():
    data = _data()
    data['arm_rate_hz'] = 250.0
    assert ArmBusConfig.from_dict(data).loads[0].load == pytest.approx(0.54675)
    data['bus_load_limit'] = 0.5
    with pytest.raises(ConfigError, match=r'54\.7 % \(limit 50 %'):
        ArmBusConfig.from_dict(data)


def test_slow_bus_is_refused_too():
    data = _data()
    data['buses'][0]['bitrate'] = 125_000
    with pytest.raises(ConfigError, match=r'on 125000 bit/s = 196\.8 %'):
        ArmBusConfig.from_dict(data)


@given(joints=st.integers(1, 6), rate=st.floats(1.0, 1000.0),
       bitrate=st.sampled_from([125_000, 250_000, 500_000, 1_000_000]),
       limit=st.floats(0.05, 1.0))
def test_max_rate_is_where_the_load_meets_the_limit(joints, rate, bitrate, limit):
    load = bus_load('can0', bitrate, joints, rate, 0.01, 0.01, limit)
    if rate <= 0.999 * load.max_rate_hz:
        assert load.fits
    if rate >= 1.001 * load.max_rate_hz:
        assert not load.fits
    if load.max_rate_hz > 0:
        at_max = bus_load('can0', bitrate, joints, load.max_rate_hz, 0.01, 0.01, limit)
        assert at_max.load == pytest.approx(limit)


def test_bus_config_rejects_fd_bitrates():
    with pytest.raises(ConfigError, match='bitrate'):
        CanBusConfig('can0', 5_000_000, ARM_JOINTS)


def test_pdo_codecs_match_their_mappings():
    for mapping, codec in ((p.RPDO1_MAPPING, p.RPDO1_STRUCT), (p.TPDO1_MAPPING, p.TPDO1_STRUCT),
                           (p.TPDO2_MAPPING, p.TPDO2_STRUCT)):
        assert sum(bits for _, _, bits in mapping) == 8 * codec.size
        od = p.build_object_dictionary(1, 12.0)
        assert [len(od[index]) for index, _, _ in mapping] == [bits for _, _, bits in mapping]
    assert p.torque_to_permille(1e9, 1.0) == p.INT16_MAX
    assert p.counts_to_rad(1 << 19, 1 << 20) == pytest.approx(3.141592653589793)
    assert p.rad_to_counts(-3.141592653589793, 1 << 20) == -(1 << 19)
