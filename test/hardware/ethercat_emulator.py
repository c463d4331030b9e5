"""EtherCAT slave emulator: a line of emulated ESCs with CiA 402 drives, in its own process.

Two halves live in this file:

* The emulator process (``python ethercat_emulator.py --interface IF --spec FILE``):
  a raw AF_PACKET socket on ``IF`` answers every EtherCAT frame as the line
  of slaves would (each datagram passes the slaves in order; working counters
  and the auto-increment addresses are updated; process-data frames run one
  application cycle of every slave they touched). It is controlled by JSON
  lines on stdin and answers each with one JSON line on stdout.
* :class:`EmulatedBus`, used by tests and the benchmark: it creates a veth
  pair with one end in a fresh network namespace, starts the emulator there
  (``ip netns exec``), talks to it, and deletes the namespace (and with it the
  pair) on close. :func:`netns_unavailable_reason` says why that cannot work
  on this machine (not root, no ``ip``), for ``pytest.skip``.

It must be a separate process: pysoem's ``config_map()`` holds the GIL while
it waits for answers, so an emulator thread in the master's process starves.

Control commands (``{"cmd": ..., ...}``): ``ping``; ``status`` (per slave: AL
status and status code, drive state, statusword, mode, actuals, log);
``inject_fault`` (slave, code, persistent); ``clear_fault_cause`` (slave);
``read_reg`` (slave, address, size: an ESC register, little endian);
``read_sdo`` (slave, index, subindex: an object of a CoE slave, and the log of
SDO downloads);
``drop`` (slave: it stops answering, as if its link failed); ``restore``
(slave: it answers again, with its SM watchdog expired: SAFE-OP + error
0x001B, drive in FAULT); ``al_error`` (slave, state, code, drive_reacts: the ESC drops to ``state``
with an AL error, still answering); ``mark`` (all drives start counting non-zero
targets); ``reset_log``; ``quit``.
"""

from __future__ import annotations

import json
import os
import select
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import uuid

ETH_P_ECAT = 0x88A4

CMD_APRD, CMD_APWR, CMD_APRW = 1, 2, 3
CMD_FPRD, CMD_FPWR, CMD_FPRW = 4, 5, 6
CMD_BRD, CMD_BWR, CMD_BRW = 7, 8, 9
CMD_LRD, CMD_LWR, CMD_LRW = 10, 11, 12
CMD_ARMW, CMD_FRMW = 13, 14

_READS = {CMD_APRD, CMD_FPRD, CMD_BRD, CMD_APRW, CMD_FPRW, CMD_BRW}
_WRITES = {CMD_APWR, CMD_FPWR, CMD_BWR, CMD_APRW, CMD_FPRW, CMD_BRW}


class Line:
    """The slaves of the emulated bus, in line order, answering datagrams."""

    def __init__(self, specs: list) -> None:
        """Create one :class:`esc_slave.EscSlave` per spec, in bus order."""
        from esc_slave import EscSlave

        self.slaves = [EscSlave(s, k, k == len(specs) - 1) for k, s in enumerate(specs)]
        self.by_name = {s.name: s for s in self.slaves}
        self.frames = 0

    def process(self, frame: bytearray) -> bool:
        """Process one EtherCAT frame in place (Ethernet header included); True if valid."""
        if len(frame) < 16:
            return False
        elen = struct.unpack_from('<H', frame, 14)[0]
        if elen >> 12 != 1:
            return False
        pos = 16
        end = 16 + (elen & 0x07FF)
        touched = set()
        active = [s for s in self.slaves if s.present]
        while pos + 10 <= end:
            cmd, _idx, adp, ado, dlen, _irq = struct.unpack_from('<BBHHHH', frame, pos)
            n = dlen & 0x07FF
            dpos = pos + 10
            wpos = dpos + n
            if wpos + 2 > len(frame):
                return False
            data = frame[dpos:wpos]
            wkc = struct.unpack_from('<H', frame, wpos)[0]
            if cmd in (CMD_LRD, CMD_LWR, CMD_LRW):
                laddr = adp | (ado << 16)
                rd = cmd != CMD_LWR
                wr = cmd != CMD_LRD
                for s in active:
                    inc = s.logical(rd, wr, laddr, data)
                    if inc:
                        wkc += inc
                        touched.add(s)
            elif cmd in (CMD_APRD, CMD_APWR, CMD_APRW, CMD_BRD, CMD_BWR, CMD_BRW, CMD_ARMW):
                a = adp
                for s in active:
                    hit = cmd in (CMD_BRD, CMD_BWR, CMD_BRW) or a == 0
                    if hit:
                        wkc += self._physical(s, cmd, ado, data, a)
                    a = (a + 1) & 0xFFFF
                struct.pack_into('<H', frame, pos + 2, a)
            elif cmd in (CMD_FPRD, CMD_FPWR, CMD_FPRW, CMD_FRMW):
                if cmd == CMD_FRMW:
                    ref = next((s for s in active if self._stadr(s) == adp), None)
                    if ref is not None:
                        data[:] = ref.read(ado, n)
                        wkc += 1
                        seen = False
                        for s in active:
                            if s is ref:
                                seen = True
                            elif seen:
                                s.write(ado, bytes(data))
                else:
                    for s in active:
                        if self._stadr(s) == adp:
                            wkc += self._physical(s, cmd, ado, data, 0)
            frame[dpos:wpos] = data
            struct.pack_into('<H', frame, wpos, wkc & 0xFFFF)
            pos = wpos + 2
            if not dlen & 0x8000:
                break
        if touched:
            now = time.monotonic()
            for s in touched:
                s.cycle(now)
            self.frames += 1
        return True

    @staticmethod
    def _stadr(s) -> int:
        return s.mem[0x0010] | (s.mem[0x0011] << 8)

    @staticmethod
    def _physical(s, cmd: int, ado: int, data: bytearray, adp: int) -> int:
        n = len(data)
        if cmd == CMD_ARMW:
            if adp == 0:
                data[:] = s.read(ado, n)
                return 1
            s.write(ado, bytes(data))
            return 1
        inc = 0
        if cmd in (CMD_BRD, CMD_BRW):
            cur = s.read(ado, n)
            for i in range(n):
                data[i] |= cur[i]
            inc += 1
        elif cmd in _READS:
            rd = s.read(ado, n)
            if cmd in _WRITES:
                s.write(ado, bytes(data))
                data[:] = rd
                return 3
            data[:] = rd
            inc += 1
        if cmd in (CMD_BWR, CMD_APWR, CMD_FPWR):
            s.write(ado, bytes(data))
            inc += 1
        elif cmd == CMD_BRW:
            s.write(ado, bytes(data))
            inc += 2
        return inc

    def check_watchdogs(self) -> None:
        """Run every present slave's SM watchdog."""
        now = time.monotonic()
        for s in self.slaves:
            if s.present:
                s.check_watchdog(now)

    # -- control ---------------------------------------------------------------------------
    def control(self, msg: dict) -> dict:
        """Execute one control command, return the answer."""
        from esc_slave import AL_SAFEOP, ALERR_SM_WATCHDOG

        cmd = msg.get('cmd')
        if cmd == 'ping':
            return {'ok': True, 'frames': self.frames}
        if cmd == 'status':
            out = {}
            for s in self.slaves:
                d = s.drive
                out[s.name] = {
                    'present': s.present, 'al_status': s.al_state,
                    'al_status_code': struct.unpack_from('<H', s.mem, 0x0134)[0],
                    'statusword': d.statusword(), 'state': d.state, 'mode': d.mode_display,
                    'position': d.position, 'velocity': d.velocity, 'torque': d.torque,
                    'error_code': d.error_code, 'log': d.log, 'cycles': d.cycles,
                }
            return {'ok': True, 'slaves': out, 'frames': self.frames}
        if cmd == 'reset_log':
            for s in self.slaves:
                s.drive.reset_log()
            return {'ok': True}
        if cmd == 'read_reg':
            s = self.by_name.get(msg.get('slave'))
            if s is None:
                return {'ok': False, 'error': f"unknown slave {msg.get('slave')!r}"}
            addr, size = int(msg['address']), int(msg['size'])
            return {'ok': True, 'value': int.from_bytes(s.read(addr, size), 'little')}
        if cmd == 'read_sdo':
            s = self.by_name.get(msg.get('slave'))
            if s is None or s.coe is None:
                return {'ok': False, 'error': f"no CoE slave {msg.get('slave')!r}"}
            key = (int(msg['index']), int(msg['subindex']))
            if key not in s.coe.objects:
                return {'ok': False, 'error': f'no object {key}'}
            return {'ok': True, 'value': s.coe.value(*key), 'writes': s.coe.writes}
        if cmd == 'mark':
            for s in self.slaves:
                s.drive.mark()
            return {'ok': True}
        name = msg.get('slave')
        if name not in self.by_name:
            return {'ok': False, 'error': f'unknown slave {name!r}'}
        s = self.by_name[name]
        if cmd == 'inject_fault':
            s.drive.inject_fault(int(msg.get('code', 0x5530)), bool(msg.get('persistent')))
        elif cmd == 'clear_fault_cause':
            s.drive.clear_fault_cause()
        elif cmd == 'drop':
            s.present = False
        elif cmd == 'al_error':
            s.set_al(int(msg.get('state', AL_SAFEOP)), int(msg.get('code', ALERR_SM_WATCHDOG)),
                     drive_reacts=bool(msg.get('drive_reacts', True)))
        elif cmd == 'restore':
            s.present = True
            s.set_al(AL_SAFEOP, ALERR_SM_WATCHDOG)
        else:
            return {'ok': False, 'error': f'unknown command {cmd!r}'}
        return {'ok': True}


def serve(interface: str, specs: list) -> None:
    """Run the emulator on ``interface`` until stdin closes or 'quit' arrives."""
    line = Line(specs)
    sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ECAT))
    sock.bind((interface, ETH_P_ECAT))
    sock.setblocking(False)
    stdin = sys.stdin.buffer
    out = sys.stdout
    out.write(json.dumps({'ok': True, 'ready': True, 'slaves': len(specs)}) + '\n')
    out.flush()
    buf = b''
    last_wd = time.monotonic()
    while True:
        r, _, _ = select.select([sock, stdin], [], [], 0.01)
        if sock in r:
            while True:
                try:
                    pkt, addr = sock.recvfrom(2048)
                except BlockingIOError:
                    break
                if addr[2] == socket.PACKET_OUTGOING:
                    continue
                frame = bytearray(pkt)
                if line.process(frame):
                    # The ESC of the first slave sets the U/L bit of the source MAC.
                    frame[6] |= 0x02
                    sock.send(frame)
        if stdin in r:
            chunk = os.read(stdin.fileno(), 65536)
            if not chunk:
                return
            buf += chunk
            while b'\n' in buf:
                raw, buf = buf.split(b'\n', 1)
                try:
                    msg = json.loads(raw)
                except json.JSONDecodeError as exc:
                    reply = {'ok': False, 'error': f'bad json: {exc}'}
                else:
                    if msg.get('cmd') == 'quit':
                        out.write(json.dumps({'ok': True}) + '\n')
                        out.flush()
                        return
                    reply = line.control(msg)
                out.write(json.dumps(reply) + '\n')
                out.flush()
        now = time.monotonic()
        if now - last_wd > 0.01:
            line.check_watchdogs()
            last_wd = now


def specs_from_config(config, overrides: dict | None = None, dc: bool = True,
                      watchdog_s: float = 1.0, coe: bool = True) -> list:
    """Return emulator slave specs (bus order) for a rover_wbc BusConfig.

    Args:
        config: A :class:`rover_wbc.hardware.ethercat.bus_config.BusConfig`.
        overrides: Optional per-joint dicts merged into that slave's spec (e.g.
            ``{'steer_fl': {'product_code': 1}}`` to fake a wrong slave).
        dc: Whether the emulated ESCs offer distributed clocks.
        coe: Whether the emulated drives have a CoE mailbox (SDOs; PDO mapping read
            through CoE). Without it the PDO mapping comes from the SII only.
        watchdog_s: SM watchdog of the emulated ESCs (real ones default to 0.1 s;
            the tests use more so that a stall of the shared test machine does
            not trip it).
    """
    slaves = sorted(config.slaves, key=lambda s: (s.position is None, s.position or 0))
    specs = []
    for k, s in enumerate(slaves):
        def entries(m):
            return [{'name': e.name, 'index': e.index, 'subindex': e.subindex, 'type': e.type,
                     'offset': e.offset} for e in m.entries]
        spec = {
            'name': s.name, 'device_name': f'emulated CiA402 {s.name}',
            'vendor_id': s.vendor_id, 'product_code': s.product_code,
            'revision': s.revision or 0x00010000, 'serial': 1000 + k, 'alias': s.alias or 0,
            'rx': entries(s.rx), 'tx': entries(s.tx),
            'counts_per_rad': s.scaling.counts_per_rad,
            'rated_torque_nm': s.scaling.rated_torque_nm,
            'period_s': config.cycle_period_s,
            'initial_position_counts': 0, 'dc': dc, 'watchdog_s': watchdog_s, 'coe': coe,
        }
        spec.update((overrides or {}).get(s.name, {}))
        specs.append(spec)
    return specs


def netns_unavailable_reason() -> str | None:
    """Return why a network namespace with a veth pair cannot be made here, or None."""
    if not sys.platform.startswith('linux'):
        return 'EtherCAT emulation needs Linux (veth, network namespaces, AF_PACKET)'
    if os.geteuid() != 0:
        return 'EtherCAT emulation needs root (creating a netns and veth pair, raw sockets)'
    if shutil.which('ip') is None:
        return "EtherCAT emulation needs the 'ip' command (iproute2)"
    probe = f'rwp{uuid.uuid4().hex[:8]}'
    r = subprocess.run(['ip', 'netns', 'add', probe], capture_output=True, text=True)
    if r.returncode != 0:
        return f'cannot create a network namespace here: {r.stderr.strip()}'
    subprocess.run(['ip', 'netns', 'delete', probe], capture_output=True)
    return None


class EmulatorError(RuntimeError):
    """The emulator process failed or answered with an error."""


class EmulatedBus:
    """A veth pair with the emulator on its far end, inside a private network namespace.

    Attributes:
        interface: Name of the master-side interface (in this namespace).
        namespace: Name of the network namespace holding the emulator.
    """

    def __init__(self, specs: list, tag: str | None = None, rt_priority: int = 1) -> None:
        """Create the namespace and the veth pair, start the emulator, wait until it listens.

        Args:
            specs: Slave specs in bus order (see :func:`specs_from_config`).
            tag: Suffix of the interface and namespace names (default: random).
            rt_priority: SCHED_FIFO priority of the emulator process (0: normal scheduling).
        """
        tag = tag or uuid.uuid4().hex[:8]
        self.interface = f'ecm{tag}'[:15]
        self._peer = f'ecs{tag}'[:15]
        self.namespace = f'ecns{tag}'[:15]
        self._proc = None
        self._created = False
        self._spec_file = None
        try:
            self._setup(specs, rt_priority)
        except BaseException:
            self.close()
            raise

    def _ip(self, *args: str) -> None:
        r = subprocess.run(['ip', *args], capture_output=True, text=True)
        if r.returncode != 0:
            raise EmulatorError(f"ip {' '.join(args)} failed: {r.stderr.strip()}")

    def _setup(self, specs: list, rt_priority: int) -> None:
        self._ip('netns', 'add', self.namespace)
        self._created = True
        self._ip('link', 'add', self.interface, 'type', 'veth', 'peer', 'name', self._peer)
        self._ip('link', 'set', self._peer, 'netns', self.namespace)
        self._ip('link', 'set', self.interface, 'up')
        self._ip('netns', 'exec', self.namespace, 'ip', 'link', 'set', self._peer, 'up')
        # No IPv6 autoconfiguration chatter on the bus (best effort: sysctl may be absent).
        subprocess.run(['sysctl', '-qw', f'net.ipv6.conf.{self.interface}.disable_ipv6=1'],
                       capture_output=True)
        fd, self._spec_file = tempfile.mkstemp(prefix='ecat-emu-', suffix='.json')
        with os.fdopen(fd, 'w') as f:
            json.dump(specs, f)
        here = os.path.dirname(os.path.abspath(__file__))
        env = dict(os.environ, PYTHONPATH=here + os.pathsep + os.environ.get('PYTHONPATH', ''))
        self._proc = subprocess.Popen(
            ['ip', 'netns', 'exec', self.namespace, sys.executable, '-u',
             os.path.join(here, 'ethercat_emulator.py'), '--interface', self._peer,
             '--spec', self._spec_file, '--rt-priority', str(rt_priority)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
        hello = self._readline(timeout_s=20.0)
        if not hello.get('ready'):
            raise EmulatorError(f'emulator did not start: {hello}')

    def _readline(self, timeout_s: float = 5.0) -> dict:
        assert self._proc is not None and self._proc.stdout is not None
        r, _, _ = select.select([self._proc.stdout], [], [], timeout_s)
        if not r:
            raise EmulatorError(f'emulator silent for {timeout_s} s')
        raw = self._proc.stdout.readline()
        if not raw:
            err = self._proc.stderr.read().decode(errors='replace') if self._proc.stderr else ''
            raise EmulatorError(f'emulator exited (rc={self._proc.poll()}): {err[-2000:]}')
        return json.loads(raw)

    def command(self, cmd: str, **kw) -> dict:
        """Send one control command and return the emulator's answer.

        Raises:
            EmulatorError: If the emulator is gone or refused the command.
        """
        if self._proc is None or self._proc.poll() is not None:
            raise EmulatorError('emulator is not running')
        self._proc.stdin.write((json.dumps({'cmd': cmd, **kw}) + '\n').encode())
        self._proc.stdin.flush()
        reply = self._readline()
        if not reply.get('ok'):
            raise EmulatorError(f'{cmd}: {reply.get("error")}')
        return reply

    def status(self) -> dict:
        """Per-slave state of the emulated bus (see the module docstring)."""
        return self.command('status')['slaves']

    def close(self) -> None:
        """Stop the emulator and delete the namespace (and the veth pair with it)."""
        proc, self._proc = self._proc, None
        if proc is not None:
            try:
                if proc.poll() is None:
                    proc.stdin.write(b'{"cmd": "quit"}\n')
                    proc.stdin.flush()
                    proc.wait(timeout=3)
            except (OSError, subprocess.TimeoutExpired, ValueError):
                proc.kill()
                proc.wait(timeout=3)
            for f in (proc.stdin, proc.stdout, proc.stderr):
                if f is not None:
                    f.close()
        if self._created:
            subprocess.run(['ip', 'link', 'delete', self.interface], capture_output=True)
            subprocess.run(['ip', 'netns', 'delete', self.namespace], capture_output=True)
            self._created = False
        if self._spec_file:
            try:
                os.unlink(self._spec_file)
            except OSError:
                pass
            self._spec_file = None

    def __enter__(self) -> EmulatedBus:
        """Return self."""
        return self

    def __exit__(self, *exc) -> None:
        """Close the bus."""
        self.close()


def main(argv: list | None = None) -> int:
    """Command-line entry point of the emulator process."""
    import argparse

    p = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    p.add_argument('--interface', required=True)
    p.add_argument('--spec', required=True, help='JSON list of slave specs, bus order')
    p.add_argument('--rt-priority', type=int, default=0,
                   help='SCHED_FIFO priority for the emulator (0: leave the scheduler alone)')
    a = p.parse_args(argv)
    if a.rt_priority > 0:
        # An ESC answers within microseconds; on a loaded machine the emulator would
        # otherwise wait for a time slice longer than SOEM's 2 ms datagram timeout. The
        # emulator only runs when a frame arrives, so it cannot starve the machine.
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(a.rt_priority))
        except (OSError, AttributeError):
            pass
    with open(a.spec) as f:
        specs = json.load(f)
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    try:
        serve(a.interface, specs)
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == '__main__':
    sys.exit(main())
