"""CoE (CANopen over EtherCAT) SDO server of an emulated drive: object dictionary, mailbox.

Expedited SDO upload and download only (every object here is at most 4
bytes), with the abort codes of CiA 301 for unknown objects, read-only
objects and wrong sizes. The mailbox framing (6-byte mailbox header, 2-byte
CoE header, 8-byte SDO) is done by :meth:`CoeServer.handle`.
"""

from __future__ import annotations

import struct

MBX_HEADER = struct.Struct('<HHBB')      # length, address, channel/priority, type/counter
MBXT_COE = 0x03
COE_SDO_REQUEST = 2
COE_SDO_RESPONSE = 3

ABORT_UNSUPPORTED = 0x05040001          # client/server command specifier not valid
ABORT_READ_ONLY = 0x06010002
ABORT_NO_OBJECT = 0x06020000
ABORT_LENGTH = 0x06070010

_CODES = {'int8': 'b', 'uint8': 'B', 'int16': 'h', 'uint16': 'H', 'int32': 'i', 'uint32': 'I'}
_BITS = {'int8': 8, 'uint8': 8, 'int16': 16, 'uint16': 16, 'int32': 32, 'uint32': 32}


class CoeServer:
    """Object dictionary of one emulated CiA 402 drive, answering SDO requests.

    Attributes:
        objects: (index, subindex) → [type name, value, writable].
        writes: Log of successful downloads, (index, subindex, value) in order.
    """

    def __init__(self, spec: dict) -> None:
        """Build the dictionary: identity, SM types, PDO assignment and mapping, drive objects."""
        od = {}

        def put(index, sub, typ, value, writable=False):
            od[(index, sub)] = [typ, value, writable]

        put(0x1000, 0, 'uint32', 0x00020192)            # device type: CiA 402 servo drive
        put(0x1018, 0, 'uint8', 4)
        put(0x1018, 1, 'uint32', spec.get('vendor_id') or 0)
        put(0x1018, 2, 'uint32', spec.get('product_code') or 0)
        put(0x1018, 3, 'uint32', spec.get('revision') or 0)
        put(0x1018, 4, 'uint32', spec.get('serial') or 0)
        put(0x1C00, 0, 'uint8', 4)
        for k, t in enumerate((1, 2, 3, 4), start=1):   # mailbox out/in, outputs, inputs
            put(0x1C00, k, 'uint8', t)
        for assign, pdo, entries in ((0x1C12, 0x1600, spec['rx']), (0x1C13, 0x1A00, spec['tx'])):
            put(assign, 0, 'uint8', 1)
            put(assign, 1, 'uint16', pdo)
            words = []
            pos = 0
            for e in sorted(entries, key=lambda e: e['offset']):
                if e['offset'] > pos:
                    words.append(8 * (e['offset'] - pos))            # padding entry 0x0000:00
                words.append((e['index'] << 16) | (e['subindex'] << 8) | _BITS[e['type']])
                pos = e['offset'] + _BITS[e['type']] // 8
            put(pdo, 0, 'uint8', len(words))
            for k, w in enumerate(words, start=1):
                put(pdo, k, 'uint32', w)
        put(0x6072, 0, 'uint16', 1000, True)            # max torque, per mille
        put(0x6076, 0, 'uint32', 1000, True)            # motor rated torque, mNm
        put(0x60C2, 1, 'uint8', 1, True)                # interpolation period value
        put(0x60C2, 2, 'int8', -3, True)                # interpolation period index
        put(0x605A, 0, 'int16', 2, True)                # quick stop option code
        self.objects = od
        self.writes = []

    def value(self, index: int, subindex: int) -> int:
        """Return the current value of an object (KeyError if absent)."""
        return self.objects[(index, subindex)][1]

    def handle(self, request: bytes) -> bytes | None:
        """Answer one mailbox message; return the response message (None to ignore it)."""
        if len(request) < MBX_HEADER.size + 10:
            return None
        length, _addr, _chan, typ = MBX_HEADER.unpack_from(request, 0)
        if typ & 0x0F != MBXT_COE or length < 10:
            return None
        counter = typ & 0x70
        coe = struct.unpack_from('<H', request, 6)[0]
        if coe >> 12 != COE_SDO_REQUEST:
            return None
        cmd, index, sub = struct.unpack_from('<BHB', request, 8)
        data = request[12:16]
        scs, payload = self._sdo(cmd, index, sub, data)
        # An abort travels with the CoE service 'SDO request' (ETG.1000.6), as SOEM expects.
        service = COE_SDO_REQUEST if scs == 0x80 else COE_SDO_RESPONSE
        body = struct.pack('<HBHB', service << 12, scs, index, sub) + payload
        return MBX_HEADER.pack(len(body), 0, 0, MBXT_COE | counter) + body

    def _sdo(self, cmd: int, index: int, sub: int, data: bytes) -> tuple[int, bytes]:
        obj = self.objects.get((index, sub))
        ccs = cmd >> 5
        if ccs == 2:                                    # upload request
            if obj is None:
                return self._abort(ABORT_NO_OBJECT)
            typ, value, _ = obj
            raw = struct.pack('<' + _CODES[typ], value)
            return 0x43 | ((4 - len(raw)) << 2), raw + bytes(4 - len(raw))
        if ccs == 1:                                    # download initiate
            if not cmd & 0x02:
                return self._abort(ABORT_UNSUPPORTED)   # only expedited transfers here
            if obj is None:
                return self._abort(ABORT_NO_OBJECT)
            typ, _, writable = obj
            if not writable:
                return self._abort(ABORT_READ_ONLY)
            n = 4 - ((cmd >> 2) & 0x03) if cmd & 0x01 else 4
            if n != _BITS[typ] // 8:
                return self._abort(ABORT_LENGTH)
            value = struct.unpack('<' + _CODES[typ], data[:n])[0]
            obj[1] = value
            self.writes.append((index, sub, value))
            return 0x60, bytes(4)
        return self._abort(ABORT_UNSUPPORTED)

    @staticmethod
    def _abort(code: int) -> tuple[int, bytes]:
        return 0x80, struct.pack('<I', code)
