"""Benchmark of the CAN arm bus against the emulated arm on python-can ``virtual`` buses.

Run from a source checkout (the emulated drives live in
``test/hardware/can_emulator.py``)::

    python -m rover_wbc.hardware.bench_can [--duration 3] [--rates 100 250 326]

Prints, per arm rate: CAN frames per second on the wire (counted by a
listening bus object), SYNC interval p50 / p99 / max, the fraction of cycles
whose twelve TPDOs all came back before the next cycle, cycle overruns, and
the heartbeat-loss detection latency against the configured bound. Also the
raw frame rate of the virtual bus between two threads, for reference.
Figures depend on the machine; nothing here is asserted.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import threading
import time
import uuid

import can
import numpy as np

from rover_wbc.exceptions import BusFaultError, ConfigError
from rover_wbc.hardware.can_arm import ArmBusConfig, CanArmBus
from rover_wbc.names import ARM_JOINTS

_TEST_DIR = Path(__file__).resolve().parents[2] / 'test' / 'hardware'


def _emulator():
    """Import the emulated drives from the source tree's test directory."""
    if not (_TEST_DIR / 'can_emulator.py').is_file():
        raise SystemExit(f'bench_can needs a source checkout: {_TEST_DIR}/can_emulator.py '
                         f'not found')
    sys.path.insert(0, str(_TEST_DIR))
    import can_emulator  # only importable from a source checkout

    return can_emulator


class _FrameCounter:
    """A third bus object on the channel that counts every frame it sees."""

    def __init__(self, channel: str) -> None:
        self.bus = can.Bus(interface='virtual', channel=channel)
        self.count = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            if self.bus.recv(timeout=0.05) is not None:
                self.count += 1

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        self.bus.shutdown()


def raw_virtual_rate(duration_s: float) -> float:
    """Return frames/s from one thread's bus to another's on a virtual channel."""
    channel = f'raw-{uuid.uuid4().hex[:8]}'
    tx = can.Bus(interface='virtual', channel=channel)
    rx = can.Bus(interface='virtual', channel=channel)
    received = 0
    done = threading.Event()

    def receive() -> None:
        nonlocal received
        while not done.is_set() or rx.recv(timeout=0) is not None:
            if rx.recv(timeout=0.01) is not None:
                received += 1

    thread = threading.Thread(target=receive, daemon=True)
    thread.start()
    msg = can.Message(arbitration_id=0x181, data=bytes(6), is_extended_id=False)
    start = time.perf_counter()
    while time.perf_counter() - start < duration_s:
        tx.send(msg)
    done.set()
    thread.join()
    elapsed = time.perf_counter() - start
    tx.shutdown()
    rx.shutdown()
    return received / elapsed


def run_rate(emu, arm_rate_hz: float, duration_s: float, two_buses: bool) -> dict:
    """Run the emulated arm at ``arm_rate_hz`` for ``duration_s``; return the figures."""
    tag = uuid.uuid4().hex[:8]
    layout = ({f'a-{tag}': ARM_JOINTS[:3], f'b-{tag}': ARM_JOINTS[3:]} if two_buses
              else {f'arm-{tag}': ARM_JOINTS})
    config = ArmBusConfig.from_dict(emu.arm_config_data(layout, arm_rate_hz=arm_rate_hz))
    buses = [emu.EmulatedBus(bus.channel, [
        emu.EmulatedDrive(config.drive(j).node_id, config.drive(j).rated_torque_nm)
        for j in bus.joints]) for bus in config.buses]
    counters = [_FrameCounter(bus.channel) for bus in config.buses]
    arm = CanArmBus(config)
    try:
        arm.start()
        base = sum(c.count for c in counters)
        stats0 = arm.stats()
        start = time.perf_counter()
        deadline = start + duration_s
        false_alarm = ''
        while time.perf_counter() < deadline:
            try:
                arm.write(np.zeros(len(ARM_JOINTS)))
            except BusFaultError as exc:
                false_alarm = str(exc)
                break
            time.sleep(0.001)
        elapsed = time.perf_counter() - start
        frames = sum(c.count for c in counters) - base
        stats = arm.stats()
        cycles = stats.cycles - stats0.cycles
        complete = stats.feedback_complete - stats0.feedback_complete
        intervals = stats.sync_intervals_s[-max(cycles - 1, 1):]
        latency = float('nan')
        if not false_alarm:
            buses[-1].drives[-1].stop_heartbeat()
            wait_until = time.monotonic() + 2.0
            while not arm.faults and time.monotonic() < wait_until:
                time.sleep(0.001)
            latency = arm.faults[0].latency_s if arm.faults else float('nan')
    finally:
        arm.stop()
        for counter in counters:
            counter.close()
        for bus in buses:
            bus.close()
    return {
        'rate': arm_rate_hz, 'buses': len(config.buses), 'frames_per_s': frames / elapsed,
        'cycles_per_s': cycles / elapsed,
        'p50_ms': 1e3 * float(np.percentile(intervals, 50)),
        'p99_ms': 1e3 * float(np.percentile(intervals, 99)),
        'max_ms': 1e3 * float(intervals.max()),
        'complete': complete / max(cycles, 1), 'overruns': stats.overruns - stats0.overruns,
        'load': max(load.load for load in config.loads),
        'hb_latency_ms': 1e3 * latency, 'false_alarm': false_alarm,
        'hb_bound_ms': 1e3 * config.heartbeat_detection_bound_s,
    }


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print a table."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--duration', type=float, default=3.0, help='seconds per rate')
    parser.add_argument('--rates', type=float, nargs='+', default=[100.0, 250.0, 326.0],
                        help='arm rates on one 1 Mbit/s bus, Hz')
    parser.add_argument('--two-bus-rate', type=float, default=650.0,
                        help='arm rate for the two-bus run, Hz (0 to skip)')
    args = parser.parse_args(argv)
    emu = _emulator()
    print(f'virtual bus, one thread to another: {raw_virtual_rate(1.0):,.0f} frames/s')
    runs = [(rate, False) for rate in args.rates]
    if args.two_bus_rate > 0:
        runs.append((args.two_bus_rate, True))
    header = (f'{"rate Hz":>8} {"buses":>5} {"load %":>6} {"frames/s":>9} {"cycles/s":>8} '
              f'{"SYNC p50 ms":>11} {"p99 ms":>7} {"max ms":>7} {"TPDOs in time":>13} '
              f'{"overruns":>8} {"HB loss ms":>10} {"bound ms":>8}')
    print(header)
    for rate, two_buses in runs:
        try:
            r = run_rate(emu, rate, args.duration, two_buses)
        except ConfigError as exc:
            print(f'{rate:8.0f} refused: {exc}')
            continue
        print(f'{r["rate"]:8.0f} {r["buses"]:5d} {100 * r["load"]:6.1f} '
              f'{r["frames_per_s"]:9.0f} {r["cycles_per_s"]:8.1f} {r["p50_ms"]:11.3f} '
              f'{r["p99_ms"]:7.3f} {r["max_ms"]:7.3f} {100 * r["complete"]:12.1f}% '
              f'{r["overruns"]:8d} {r["hb_latency_ms"]:10.1f} {r["hb_bound_ms"]:8.1f}')
        if r['false_alarm']:
            print(f'         fault during the run (false alarm?): {r["false_alarm"]}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
