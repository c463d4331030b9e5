"""The EtherCAT benchmark script and its bus scan, run briefly against the emulator."""

from __future__ import annotations

import re

from rover_wbc.hardware import bench_ethercat


def test_scan_lists_the_emulated_slaves(ethercat_bus_factory, ethercat_emulated_config, capsys):
    from ethercat_emulator import specs_from_config

    bus = ethercat_bus_factory(specs_from_config(ethercat_emulated_config))
    assert bench_ethercat.scan(bus.interface) == 0
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith('position')]
    assert len(lines) == 8
    s = ethercat_emulated_config.slave('steer_fl')
    assert f'vendor_id 0x{s.vendor_id:08X} product_code 0x{s.product_code:08X}' in lines[0]


def test_benchmark_runs_and_prints_its_figures(ethercat_netns_ok, capsys):
    assert bench_ethercat.main(['--cycles', '200']) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    fields = dict(kv.split('=') for kv in last.split())
    assert set(fields) == {'cycles', 'rate_hz', 'period_p50_us', 'period_p99_us',
                           'period_max_us', 'jitter_p99_us', 'exchange_p50_us',
                           'exchange_p99_us', 'wkc_errors', 'faults'}
    assert fields['cycles'] == '200'
    assert all(re.fullmatch(r'[0-9.]+', v) for v in fields.values())
