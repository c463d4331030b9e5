"""Register-level model of one EtherCAT slave controller (ESC) with an SII EEPROM.

Enough of an ESC for SOEM to bring a slave to OP with the PDO mapping
described only in the SII (no CoE mailbox): ESC information registers, the
configured station address and alias, the AL state machine (status follows
control, with the checks an ESC application does on SAFE-OP and OP), the SII
EEPROM interface (8-byte reads, never busy), FMMUs, sync managers, process
data RAM and an SM watchdog. The CiA 402 application behind it is
:class:`esc_drive.DriveModel`.
"""

from __future__ import annotations

import struct
import time

from esc_coe import CoeServer
from esc_drive import DriveModel

REG_TYPE = 0x0000
REG_FEATURES = 0x0008
REG_STADR = 0x0010
REG_ALIAS = 0x0012
REG_DLSTAT = 0x0110
REG_ALCTL = 0x0120
REG_ALSTAT = 0x0130
REG_ALSTATCODE = 0x0134
REG_PDICTL = 0x0140
REG_EEPCTL = 0x0502
REG_EEPADR = 0x0504
REG_EEPDAT = 0x0508
REG_FMMU0 = 0x0600
REG_SM0 = 0x0800
REG_DCTIME0 = 0x0900
REG_DCSYSTIME = 0x0910
REG_DCSOF = 0x0918
REG_DCSYSOFFSET = 0x0920

AL_INIT, AL_PREOP, AL_BOOT, AL_SAFEOP, AL_OP = 1, 2, 3, 4, 8
AL_ERROR = 0x10

ALERR_INVALID_STATE_CHANGE = 0x0011
ALERR_UNKNOWN_STATE = 0x0012
ALERR_SM_WATCHDOG = 0x001B
ALERR_INVALID_OUTPUT_CONFIG = 0x001D
ALERR_INVALID_INPUT_CONFIG = 0x001E

MBX_OUT_START = 0x1000
MBX_IN_START = 0x1080
MBX_LEN = 128
SM_OUT_START = 0x1100
SM_IN_START = 0x1180

_TYPES = {'int8': ('b', 1, 0x0002), 'uint8': ('B', 1, 0x0005), 'int16': ('h', 2, 0x0003),
          'uint16': ('H', 2, 0x0006), 'int32': ('i', 4, 0x0004), 'uint32': ('I', 4, 0x0007)}

# ESC registers the master cannot write (restored after every write).
_READ_ONLY = ((0x0000, 0x0010), (0x0110, 0x0112), (0x0130, 0x0136), (0x0140, 0x0142),
              (0x0508, 0x0510))


def pdo_struct(entries: list) -> tuple[str, list, int]:
    """Return (struct format, names, size) of a PDO image described by entry dicts."""
    fmt = '<'
    pos = 0
    names = []
    for e in sorted(entries, key=lambda e: e['offset']):
        if e['offset'] > pos:
            fmt += f"{e['offset'] - pos}x"
        code, size, _ = _TYPES[e['type']]
        fmt += code
        names.append(e['name'])
        pos = e['offset'] + size
    return fmt, names, pos


def _category(cat: int, data: bytes) -> bytes:
    if len(data) % 2:
        data += b'\x00'
    return struct.pack('<HH', cat, len(data) // 2) + data


def _pdo_category(pdo_index: int, sm: int, entries: list) -> bytes:
    raw = []
    pos = 0
    for e in sorted(entries, key=lambda e: e['offset']):
        if e['offset'] > pos:
            raw.append(struct.pack('<HBBBBH', 0, 0, 0, 0, 8 * (e['offset'] - pos), 0))
        _, size, dtype = _TYPES[e['type']]
        raw.append(struct.pack('<HBBBBH', e['index'], e['subindex'], 0, dtype, 8 * size, 0))
        pos = e['offset'] + size
    head = struct.pack('<HBBBBH', pdo_index, len(raw), sm, 0, 0, 0)
    return head + b''.join(raw)


def build_sii(spec: dict) -> bytes:
    """Build the SII EEPROM image of a drive described by ``spec`` (see EscSlave)."""
    words = [0] * 0x40
    words[0x04] = spec.get('alias') or 0
    for base, key in ((0x08, 'vendor_id'), (0x0A, 'product_code'), (0x0C, 'revision'),
                      (0x0E, 'serial')):
        v = spec.get(key) or 0
        words[base], words[base + 1] = v & 0xFFFF, v >> 16
    if spec.get('coe'):
        # Standard mailbox: SM0 receive (master -> slave), SM1 send, CoE protocol.
        words[0x18:0x1D] = [MBX_OUT_START, MBX_LEN, MBX_IN_START, MBX_LEN, 0x0004]
    words[0x3E] = 0x000F     # EEPROM size: (15 + 1) kbit
    words[0x3F] = 0x0001     # SII version
    img = struct.pack('<64H', *words)
    name = spec['device_name'].encode()[:40]
    strings = bytes([1, len(name)]) + name
    general = bytearray(32)
    general[3] = 1           # name string index
    if spec.get('coe'):
        general[5] = 0x0D    # CoE details: SDO, PDO assign, PDO configuration (no complete access)
    mbx_len, mbx_en = (MBX_LEN, 1) if spec.get('coe') else (0, 0)
    fmmu = bytes([1, 2])     # FMMU0 outputs, FMMU1 inputs
    rx_size = pdo_struct(spec['rx'])[2]
    tx_size = pdo_struct(spec['tx'])[2]
    sm = b''.join((
        struct.pack('<HHBBBB', MBX_OUT_START, mbx_len, 0x26, 0, mbx_en, 1),   # mailbox out
        struct.pack('<HHBBBB', MBX_IN_START, mbx_len, 0x22, 0, mbx_en, 2),    # mailbox in
        struct.pack('<HHBBBB', SM_OUT_START, rx_size, 0x64, 0, 1, 3),
        struct.pack('<HHBBBB', SM_IN_START, tx_size, 0x20, 0, 1, 4),
    ))
    img += _category(10, strings) + _category(30, bytes(general)) + _category(40, fmmu)
    img += _category(41, sm)
    img += _category(50, _pdo_category(0x1A00, 3, spec['tx']))
    img += _category(51, _pdo_category(0x1600, 2, spec['rx']))
    img += struct.pack('<H', 0xFFFF)
    return img


class EscSlave:
    """One emulated slave: ESC registers, SII, FMMU-mapped process data, CiA 402 drive.

    ``spec`` keys: name, device_name, vendor_id, product_code, revision, serial,
    alias, rx / tx (lists of {name, index, subindex, type, offset}),
    counts_per_rad, rated_torque_nm, period_s, initial_position_counts, dc,
    coe, watchdog_s, supported_modes.
    """

    def __init__(self, spec: dict, position: int, is_last: bool) -> None:
        """Power the slave on in INIT."""
        self.spec = spec
        self.name = spec['name']
        self.present = True
        self.mem = bytearray(0x10000)
        self.sii = build_sii(spec)
        self.dc = bool(spec.get('dc', False))
        self._is_last = is_last
        self.rx_fmt, self.rx_names, self.rx_size = pdo_struct(spec['rx'])
        self.tx_fmt, self.tx_names, self.tx_size = pdo_struct(spec['tx'])
        self.drive = DriveModel(self.name, spec['period_s'], spec['counts_per_rad'],
                                spec['rated_torque_nm'], spec.get('initial_position_counts', 0))
        self.drive.supported_modes = tuple(spec.get('supported_modes', self.drive.supported_modes))
        self.watchdog_s = spec.get('watchdog_s', 0.1)
        self.coe = CoeServer(spec) if spec.get('coe') else None
        self._mbx_full = False
        self._last_output_time = None
        self._fmmus = []
        m = self.mem
        struct.pack_into('<BBHBBH', m, REG_TYPE, 0x04, 0x01, 0x0001, 8, 8, 8)
        m[0x0007] = 0x0F                              # ports 0 and 1: MII
        struct.pack_into('<H', m, REG_FEATURES, 0x000C if self.dc else 0x0000)
        struct.pack_into('<H', m, REG_ALIAS, spec.get('alias') or 0)
        # DL status: port 0 link + communication; port 1 the same unless last in line.
        dl = 0x0010 | 0x0200
        dl |= 0x0400 if is_last else 0x0020 | 0x0800
        dl |= 0x1000 | 0x4000                         # ports 2 and 3 closed
        struct.pack_into('<H', m, REG_DLSTAT, dl)
        struct.pack_into('<H', m, REG_ALSTAT, AL_INIT)
        struct.pack_into('<H', m, REG_EEPCTL, 0x0040)  # 8-byte reads, idle
        self._ro = bytes(m[:0x0600])
        self.outputs_seen = 0
        self._dc_offset = 0
        self.write_tx()

    # -- state -----------------------------------------------------------------------------
    @property
    def al_state(self) -> int:
        """AL status (state bits and error flag)."""
        return struct.unpack_from('<H', self.mem, REG_ALSTAT)[0]

    def set_al(self, state: int, error_code: int | None = None, drive_reacts: bool = True) -> None:
        """Set AL status, with the error flag and status code when ``error_code`` is given.

        Leaving OP faults the drive (its fault reaction) unless ``drive_reacts`` is False.
        """
        if error_code is None:
            struct.pack_into('<H', self.mem, REG_ALSTAT, state)
            struct.pack_into('<H', self.mem, REG_ALSTATCODE, 0)
        else:
            struct.pack_into('<H', self.mem, REG_ALSTAT, state | AL_ERROR)
            struct.pack_into('<H', self.mem, REG_ALSTATCODE, error_code)
        self._ro = self._ro[:REG_ALSTAT] + bytes(self.mem[REG_ALSTAT:REG_ALSTAT + 6]) + \
            self._ro[REG_ALSTAT + 6:]
        if state & 0x0F != AL_OP and drive_reacts:
            self.drive.communication_lost()

    def _sm(self, n: int) -> tuple[int, int, int]:
        start, length, ctrl, _status, act = struct.unpack_from('<HHBBB', self.mem, REG_SM0 + 8 * n)
        return start, length, act & 1

    def _al_control(self, value: int) -> None:
        req = value & 0x0F
        ack = bool(value & 0x10)
        cur_status = self.al_state
        cur = cur_status & 0x0F
        if cur_status & AL_ERROR and not ack and req != AL_INIT:
            return  # an error must be acknowledged first
        if req not in (AL_INIT, AL_PREOP, AL_BOOT, AL_SAFEOP, AL_OP):
            self.set_al(cur, ALERR_UNKNOWN_STATE)
            return
        if req == AL_BOOT:
            self.set_al(cur, ALERR_INVALID_STATE_CHANGE)
            return
        up = {AL_INIT: (AL_INIT, AL_PREOP), AL_PREOP: (AL_INIT, AL_PREOP, AL_SAFEOP),
              AL_SAFEOP: (AL_INIT, AL_PREOP, AL_SAFEOP, AL_OP),
              AL_OP: (AL_INIT, AL_PREOP, AL_SAFEOP, AL_OP)}
        if req not in up[cur]:
            self.set_al(cur, ALERR_INVALID_STATE_CHANGE)
            return
        if req in (AL_SAFEOP, AL_OP) and cur in (AL_PREOP, AL_INIT):
            out = self._sm(2)
            if out[0] != SM_OUT_START or out[1] != self.rx_size or not out[2]:
                self.set_al(cur, ALERR_INVALID_OUTPUT_CONFIG)
                return
            inp = self._sm(3)
            if inp[0] != SM_IN_START or inp[1] != self.tx_size or not inp[2]:
                self.set_al(cur, ALERR_INVALID_INPUT_CONFIG)
                return
        if req == AL_OP and cur != AL_OP:
            self._last_output_time = None
        self.set_al(req)

    def _eeprom(self) -> None:
        cmd = struct.unpack_from('<H', self.mem, REG_EEPCTL)[0]
        if cmd & 0x0700 == 0x0100:
            addr = struct.unpack_from('<I', self.mem, REG_EEPADR)[0] & 0xFFFF
            chunk = self.sii[2 * addr:2 * addr + 8]
            chunk = chunk + b'\xff' * (8 - len(chunk))
            self.mem[REG_EEPDAT:REG_EEPDAT + 8] = chunk
            self._ro = self._ro[:REG_EEPDAT] + chunk + self._ro[REG_EEPDAT + 8:]
        struct.pack_into('<H', self.mem, REG_EEPCTL, 0x0040)

    def _rebuild_fmmus(self) -> None:
        fm = []
        for n in range(8):
            log, length, _sb, _eb, phys, _psb, typ, act = struct.unpack_from(
                '<IHBBHBBB', self.mem, REG_FMMU0 + 16 * n)
            if act & 1 and length:
                fm.append((log, length, phys, typ))
        self._fmmus = fm

    # -- datagram access -------------------------------------------------------------------
    def read(self, ado: int, n: int) -> bytes:
        """Physical read of ``n`` bytes at ``ado``."""
        if self.dc and REG_DCSYSTIME < ado + n and ado < REG_DCSYSTIME + 8:
            struct.pack_into('<Q', self.mem, REG_DCSYSTIME, self.system_time())
        out = bytes(self.mem[ado:ado + n])
        if self.coe is not None and ado <= MBX_IN_START + MBX_LEN - 1 < ado + n:
            self._set_mailbox_full(False)   # reading the last byte empties the send mailbox
        return out

    def _set_mailbox_full(self, full: bool) -> None:
        self._mbx_full = full
        self.mem[REG_SM0 + 8 + 5] = 0x08 if full else 0x00
        self.mem[REG_SM0 + 5] = 0x00    # receive mailbox: always processed at once

    def _mailbox_request(self) -> None:
        reply = self.coe.handle(bytes(self.mem[MBX_OUT_START:MBX_OUT_START + MBX_LEN]))
        if reply is None:
            return
        for index, sub, value in self.coe.writes[-1:]:
            if (index, sub) == (0x6072, 0):
                self.drive.max_torque_permille = value
        self.mem[MBX_IN_START:MBX_IN_START + MBX_LEN] = reply + bytes(MBX_LEN - len(reply))
        self._set_mailbox_full(True)

    def write(self, ado: int, data: bytes) -> None:
        """Physical write at ``ado``, with the ESC's side effects."""
        n = len(data)
        end = ado + n
        al_ctl = REG_ALCTL < end and ado < REG_ALCTL + 2
        eep = REG_EEPCTL < end and ado < REG_EEPCTL + 2
        self.mem[ado:end] = data
        if ado < 0x0600:
            lo = max(ado, 0)
            hi = min(end, 0x0600)
            for a, b in _READ_ONLY:
                if a < hi and lo < b:
                    self.mem[a:b] = self._ro[a:b]
        if self.dc and ado <= REG_DCTIME0 < end:
            # A write to 0x0900 latches the receive times of all ports (local time, ns):
            # port 0 now, port 1 when the frame comes back from the rest of the line.
            t = time.monotonic_ns()
            struct.pack_into('<IIII', self.mem, REG_DCTIME0, t & 0xFFFFFFFF,
                             (t + 200 * (not self._is_last)) & 0xFFFFFFFF, 0, 0)
            struct.pack_into('<Q', self.mem, REG_DCSOF, t)
        if eep:
            self._eeprom()
        if REG_SM0 <= end and ado < REG_SM0 + 0x80:
            self._set_mailbox_full(self._mbx_full)  # SM status bytes are read-only
        if self.coe is not None and ado <= MBX_OUT_START + MBX_LEN - 1 < end:
            self._mailbox_request()     # writing the last byte hands the mailbox over
        if al_ctl:
            self._al_control(struct.unpack_from('<H', self.mem, REG_ALCTL)[0])
        if 0x0600 <= end and ado < 0x0700:
            self._rebuild_fmmus()

    def system_time(self) -> int:
        """DC system time in ns (local clock plus the offset register 0x0920)."""
        off = struct.unpack_from('<q', self.mem, REG_DCSYSOFFSET)[0]
        return (time.monotonic_ns() + off) & 0xFFFFFFFFFFFFFFFF

    def logical(self, cmd_read: bool, cmd_write: bool, laddr: int, data: bytearray) -> int:
        """Serve LRD/LWR/LRW on ``data`` (logical ``laddr``); return the WKC increment."""
        inc_r = inc_w = 0
        n = len(data)
        for log, length, phys, typ in self._fmmus:
            lo = max(log, laddr)
            hi = min(log + length, laddr + n)
            if lo >= hi:
                continue
            p = phys + (lo - log)
            d = lo - laddr
            if typ & 1 and cmd_read:
                data[d:d + hi - lo] = self.mem[p:p + hi - lo]
                inc_r = 1
            if typ & 2 and cmd_write:
                self.mem[p:p + hi - lo] = data[d:d + hi - lo]
                inc_w = 1
                self.outputs_seen += 1
        if cmd_read and cmd_write:
            return inc_r + 2 * inc_w
        return inc_r + inc_w

    # -- application -----------------------------------------------------------------------
    def write_tx(self) -> None:
        """Copy the drive's TxPDO values into the input SM buffer."""
        tx = self.drive.tx_values()
        struct.pack_into(self.tx_fmt, self.mem, SM_IN_START, *(tx[k] for k in self.tx_names))

    def cycle(self, now: float) -> None:
        """Run one application cycle after a process-data frame."""
        state = self.al_state & 0x0F
        if state == AL_OP and not self.al_state & AL_ERROR:
            vals = struct.unpack_from(self.rx_fmt, self.mem, SM_OUT_START)
            self._last_output_time = now
            self.drive.step(dict(zip(self.rx_names, vals, strict=True)))
        else:
            self.drive.step(None)
        self.write_tx()

    def check_watchdog(self, now: float) -> None:
        """Drop from OP to SAFE-OP with error 0x001B if outputs stopped for watchdog_s."""
        if (self.al_state == AL_OP and self._last_output_time is not None
                and now - self._last_output_time > self.watchdog_s):
            self.set_al(AL_SAFEOP, ALERR_SM_WATCHDOG)
