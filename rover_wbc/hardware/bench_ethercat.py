"""Benchmark of the EtherCAT master's 1 kHz cycle against the emulated wheel-module drives.

Run from the source tree, as root (it creates a network namespace and a veth
pair, and opens raw sockets)::

    python -m rover_wbc.hardware.bench_ethercat --cycles 10000

It starts the slave emulator of the test suite (test/hardware/ethercat_emulator.py,
so the source tree is needed) in its own namespace, brings the real pysoem
master up to OP with all eight drives enabled, and runs ``--cycles`` cycles of
``read()`` + ``write()`` paced at ``--rate`` Hz with a sinusoidal steering and
wheel-torque command. It prints the achieved cycle rate, the period
p50/p99/max, the jitter against the nominal period, the time the exchange
itself takes, and the number of cycles with a wrong working counter. The last
line is machine-readable.

``--scan --interface NIC`` instead lists the slaves found on a real bus (bus
position, name, vendor id, product code, revision) so that their identity can
be copied into config/ethercat_bus.yaml.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import math
import pathlib
import sys
import time

import numpy as np


def _emulator_module():
    here = pathlib.Path(__file__).resolve()
    test_dir = here.parents[2] / 'test' / 'hardware'
    if not (test_dir / 'ethercat_emulator.py').is_file():
        sys.exit('bench_ethercat needs the source tree: test/hardware/ethercat_emulator.py '
                 f'not found under {here.parents[2]}')
    sys.path.insert(0, str(test_dir))
    # A test fixture, not a dependency: loaded by name from the source tree.
    return importlib.import_module('ethercat_emulator')


def _wait_until(t_next: float) -> None:
    """Sleep until ``t_next`` (monotonic s): coarse sleep, then a short spin for precision."""
    while True:
        d = t_next - time.monotonic()
        if d <= 0:
            return
        if d > 3e-4:
            time.sleep(d - 2e-4)


def scan(interface: str) -> int:
    """Print the slaves on a real bus; return a process exit status."""
    import pysoem

    m = pysoem.Master()
    try:
        m.open(interface)
    except ConnectionError as exc:
        print(f'cannot open {interface}: {exc} (needs root or CAP_NET_RAW)')
        return 1
    try:
        n = m.config_init(release_gil=True)
        if n <= 0:
            print(f'no EtherCAT slave answered on {interface}')
            return 1
        for k, s in enumerate(m.slaves):
            print(f'position {k + 1}: {s.name!r} vendor_id 0x{s.man:08X} '
                  f'product_code 0x{s.id:08X} revision 0x{s.rev:08X}')
    finally:
        m.close()
    return 0


def percentile_us(x: np.ndarray, q: float) -> float:
    """Return the q-th percentile of ``x`` (s) in µs."""
    return float(np.percentile(x, q) * 1e6)


def main(argv: list | None = None) -> int:
    """Run the benchmark; return a process exit status."""
    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--cycles', type=int, default=10000, help='cycles to time (default 10000)')
    p.add_argument('--rate', type=float, default=1000.0, help='cycle rate in Hz (default 1000)')
    p.add_argument('--config', default=None, help='bus YAML (default config/ethercat_bus.yaml)')
    p.add_argument('--scan', action='store_true', help='list the slaves of a real bus and exit')
    p.add_argument('--interface', default=None, help='NIC for --scan')
    p.add_argument('--fifo', type=int, default=0, metavar='PRIO',
                   help='run the master loop with SCHED_FIFO priority PRIO (default: normal)')
    a = p.parse_args(argv)
    if a.scan:
        if not a.interface:
            p.error('--scan needs --interface')
        return scan(a.interface)
    if a.cycles < 100 or not 10.0 <= a.rate <= 10000.0:
        p.error('need --cycles >= 100 and 10 <= --rate <= 10000')

    from rover_wbc.hardware.ethercat import EtherCatMaster, load_bus_config
    from rover_wbc.hardware.ethercat.bus_config import default_config_path

    emu = _emulator_module()
    reason = emu.netns_unavailable_reason()
    if reason:
        print(f'cannot run: {reason}')
        return 1
    cfg = load_bus_config(a.config or default_config_path())
    cfg = dataclasses.replace(cfg, cycle_period_s=1.0 / a.rate)
    period = cfg.cycle_period_s
    if a.fifo > 0:
        import os

        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(a.fifo))
        except OSError as exc:
            print(f'cannot set SCHED_FIFO {a.fifo}: {exc}')
            return 1
    with emu.EmulatedBus(emu.specs_from_config(cfg, watchdog_s=0.1)) as bus:
        master = EtherCatMaster(cfg.with_interface(bus.interface))
        t0 = time.monotonic()
        master.open()
        print(f'bring-up to OP with 8 drives enabled: {1e3 * (time.monotonic() - t0):.1f} ms '
              f'(distributed clocks: {"on" if master.dc_active else "not offered"}; '
              f'scheduling: {"SCHED_FIFO " + str(a.fifo) if a.fifo else "normal"})')
        n = a.cycles
        starts = np.empty(n)
        exch = np.empty(n)
        wkc_bad = 0
        faults = 0
        t_next = time.monotonic()
        for k in range(n):
            _wait_until(t_next)
            t_start = time.monotonic()
            st = master.read()
            ph = 2.0 * math.pi * k * period
            if st.fault is None:
                master.write(0.3 * math.sin(0.5 * ph) * np.ones(4), 'torque',
                             1.0 * math.sin(ph) * np.ones(4))
            else:
                faults += 1
                master.reset_fault()
            t_end = time.monotonic()
            starts[k] = t_start
            exch[k] = t_end - t_start
            wkc_bad += not st.wkc_ok
            t_next += period
            if t_end > t_next + 10 * period:     # far behind (stall): do not burst
                t_next = t_end
        emu_frames = bus.command('ping')['frames']
        master.close()
    periods = np.diff(starts)
    jitter = np.abs(periods - period)
    rate = (n - 1) / (starts[-1] - starts[0])
    print(f'cycles {n} at nominal {a.rate:.0f} Hz: achieved {rate:.2f} Hz')
    print(f'period   p50 {percentile_us(periods, 50):8.1f} us  p99 '
          f'{percentile_us(periods, 99):8.1f} us  max {periods.max() * 1e6:8.1f} us')
    print(f'jitter   p50 {percentile_us(jitter, 50):8.1f} us  p99 '
          f'{percentile_us(jitter, 99):8.1f} us  max {jitter.max() * 1e6:8.1f} us')
    print(f'exchange p50 {percentile_us(exch, 50):8.1f} us  p99 '
          f'{percentile_us(exch, 99):8.1f} us  max {exch.max() * 1e6:8.1f} us '
          '(read + write, frame round trip included)')
    print(f'wrong working counter: {wkc_bad} cycles; bus faults: {faults}; '
          f'emulator frames: {emu_frames}')
    print(f'cycles={n} rate_hz={rate:.2f} period_p50_us={percentile_us(periods, 50):.1f} '
          f'period_p99_us={percentile_us(periods, 99):.1f} '
          f'period_max_us={periods.max() * 1e6:.1f} jitter_p99_us={percentile_us(jitter, 99):.1f} '
          f'exchange_p50_us={percentile_us(exch, 50):.1f} '
          f'exchange_p99_us={percentile_us(exch, 99):.1f} wkc_errors={wkc_bad} faults={faults}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
