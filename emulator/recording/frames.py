"""The host bus as decoded frames, and the readings the host got out of them.

``FrameDecoder`` runs in the recording's writer. The bus messages come from
the recording's wire log on the bus (``emulator.recording.session.BusFrames``),
which gets each transaction after every tap (faults included), so what is
decoded is what the host received. Each message becomes one ``/bus/frames`` record (command,
fields, check ok); every successful exchange also goes to the topic of its
command, ``/host/<module>/<command>``, with the fields the host decoded (the
same ``protocol.parse_response``), and every four-channel sweep of the AS1540 to
``/host/battery``. It costs the host nothing and needs no hook in host code: it
works the same for an in-process host (``run``) and for a program on
``/dev/i2c-1`` (``serve``).

A request's frame is a function of its bytes and timing, and the host sends the
same few requests over and over, so each distinct one is decoded and encoded
once; a response's fields are encoded once for both of its topics, and a
successful response's frame is its encoded fields and raw bytes set into a
template that ``_frame``'s own encoding made once per command (``_Template``).
"""

from __future__ import annotations

import binascii
from collections.abc import Mapping, Sequence
from typing import Any, Final

import protocol
from emulator.chips.as1540 import AS1540, CHANNEL_BY_CODE, CMD_CHANNEL_SHIFT, FULL_SCALE
from emulator.recording import schemas
from emulator.recording.recorder import Recorder, TopicLog
from emulator.wire import WireRecord

FRAMES_TOPIC: Final = "/bus/frames"
BATTERY_TOPIC: Final = "/host/battery"
_REQUEST_CACHE_MAX: Final = 256
_IDENTIFY_CODE: Final = protocol.command("IDENTIFY").code  # the discovery request (protocol v2)
_NO_FIELDS: Final[dict[str, Any]] = {}
# a request decoded: its frame, the pending (command, answer check) or None, and the
# topic and encoded fields of a setting (None, b"" for the others)
_Request = tuple[bytes, tuple[protocol.Command, protocol.FrameCheck] | None, TopicLog | None,
                 bytes]


def command_topic(module: protocol.Module, cmd: protocol.Command) -> str:
    """A response's fields, or a request's for a command that answers nothing."""
    return f"/host/{module.value}/{cmd.name.lower()}"


def frames_config(framings: Mapping[int, protocol.Framing] | None = None,
                  as1540: AS1540 | None = None) -> dict[str, Any]:
    """What ``FrameDecoder`` needs to know of the robot, as plain data for the writer:
    each module's protocol version by address, the AS1540's address and VREF."""
    return {"versions": {addr: fr.version for addr, fr in (framings or {}).items()},
            "as1540": None if as1540 is None else (as1540.address, as1540.vref_v)}


class _Template:
    """A successful response's ``/bus/frames`` record around its three variable parts:
    the raw bytes, the encoded fields and the wire time. Made from ``_frame``'s own
    record, encoded with marks where those parts go, so it cannot drift from the
    records the other messages get."""

    def __init__(self, frame: dict[str, Any], dumps: Any, fragment: Any) -> None:
        frame.update(raw=_RAW_MARK, fields=fragment(b'"' + _FIELDS_MARK + b'"'),
                     wire_time_us=fragment(b'"' + _WIRE_MARK + b'"'))
        encoded: bytes = dumps(frame)
        self.head, rest = encoded.split(_RAW_MARK.encode())
        self.mid, rest = rest.split(b'"' + _FIELDS_MARK + b'"')
        self.wire, self.tail = rest.split(b'"' + _WIRE_MARK + b'"')

    def fill(self, raw: bytes, fields: bytes, wire_time: bytes) -> bytes:
        return b"".join((self.head, binascii.hexlify(raw), self.mid, fields, self.wire,
                         wire_time, self.tail))


_RAW_MARK: Final = "@raw@"
_FIELDS_MARK: Final = b"@fields@"
_WIRE_MARK: Final = b"@wire_time_us@"


class FrameDecoder:
    """Decodes the host bus's messages into ``rec``, in bus order, at their own times."""

    def __init__(self, rec: Recorder, config: Mapping[str, Any]) -> None:
        """``config``: ``frames_config()``'s (protocol versions, the AS1540)."""
        self.rec = rec
        self.modules = {addr: m for m, addr in protocol.MODULE_ADDRESS.items()}
        self._tables = {addr: protocol.commands_of(m) for addr, m in self.modules.items()}
        versions: Mapping[int, int] = config.get("versions") or {}
        self._framings = {addr: protocol.framing(int(versions.get(addr, 1)), addr)
                          for addr in self.modules}
        # per address: the command asked and the check its answer is framed with
        self._pending: dict[int, tuple[protocol.Command, protocol.FrameCheck]] = {}
        # decoded requests by (address, bytes, repeated START, wire time)
        self._requests: dict[tuple[int, bytes, bool, int], _Request] = {}
        # successful responses' templates by (address, CODE, repeated START)
        self._templates: dict[tuple[int, int, bool], _Template] = {}
        self._wire_times: dict[int, bytes] = {}  # the wire time's JSON by its ns
        adc = config.get("as1540")
        self._adc_addr: int | None = None if adc is None else int(adc[0])
        self._vref_v = 0.0 if adc is None else float(adc[1])
        self._adc_channel = 0
        self._sweep: dict[int, int] = {}
        rec.json_channel(FRAMES_TOPIC, schemas.FRAME)
        # each command's topic by address and CODE: its response's fields, or a
        # setting's request fields (SET_SPEED...: what the host asked for)
        self._topics: dict[int, dict[int, TopicLog]] = {}
        for addr, table in self._tables.items():
            topics = self._topics[addr] = {}
            for cmd in table.values():
                if cmd.response or cmd.request:
                    topic = command_topic(self.modules[addr], cmd)
                    rec.json_channel(topic, schemas.command_schema(
                        cmd, "response" if cmd.response else "request"))
                    topics[cmd.code] = rec.topic(topic)
        if adc is not None:
            rec.json_channel(BATTERY_TOPIC, schemas.BATTERY)
        self._frames = rec.topic(FRAMES_TOPIC)
        self._dumps = rec.encode
        self._fragment = rec.fragment

    def decode(self, records: Sequence[WireRecord]) -> None:
        """Bus messages in bus order: ``emulator.wire.WireRecord``s or ``emulator.bus.MessageRecord``s."""
        dumps, frames, tables = self._dumps, self._frames, self._tables
        for record in records:
            t = record[1]
            addr = record[2]
            data = record[4]
            if addr in tables and record[5] and data:
                if record[3]:
                    frames.log(self._response(record, t), t)
                else:
                    frames.log(self._request(record, t), t)
                continue
            frame = _frame(record, t)
            if not record[5]:
                frame["kind"] = "probe" if not data else "unknown"
                frame["error"] = "NACK"
            elif not data:
                frame["kind"] = "probe"
            elif addr == self._adc_addr:
                self._adc(record, frame, t)
            frames.log(dumps(frame), t)

    def _request(self, record: WireRecord, t: int) -> bytes:
        """A request's frame, encoded; the command it asks is now pending at its address."""
        addr, data = record[2], record[4]
        key = (addr, data, record[6], t - record[0])
        req = self._requests.get(key)
        if req is None:
            req = self._decode_request(record, t)
            if len(self._requests) >= _REQUEST_CACHE_MAX:
                self._requests.clear()
            self._requests[key] = req
        frame, pending, topic, fields = req
        if pending is None:
            self._pending.pop(addr, None)
        else:
            self._pending[addr] = pending
        if topic is not None:
            topic.log(fields, t)
        return frame

    def _decode_request(self, record: WireRecord, t: int) -> _Request:
        addr, data = record[2], record[4]
        frame = _frame(record, t)
        frame["kind"] = "request"
        cmd = self._tables[addr].get(data[0])
        if cmd is None:
            frame["check_ok"], frame["error"] = False, f"unknown CODE 0x{data[0]:02X}"
            return self._dumps(frame), None, None, b""
        frame["command"] = cmd.name
        check, answer = _checks(self._framings[addr], data)
        try:
            fields = protocol.decode_request(cmd, data, check)
        except protocol.FrameError as e:
            frame["check_ok"], frame["error"] = False, str(e)
            return self._dumps(frame), (cmd, answer), None, b""
        encoded = self._dumps(fields)
        frame["check_ok"], frame["fields"] = True, self._fragment(encoded)
        topic = self._topics[addr][cmd.code] if cmd.request and not cmd.response else None
        return self._dumps(frame), (cmd, answer), topic, encoded

    def _response(self, record: WireRecord, t: int) -> bytes:
        addr = record[2]
        pending = self._pending.get(addr)
        if pending is None:
            frame = _frame(record, t)
            frame["kind"] = "response"
            return self._dumps(frame)
        cmd, answer = pending
        try:
            fields = protocol.parse_response(cmd, record[4], answer)
        except protocol.FrameError as e:
            return self._failed(record, t, cmd, "response", False, str(e))
        except protocol.ProtocolError as answered:
            return self._failed(record, t, cmd, "error", True, _error_name(int(answered.code)))
        encoded = self._dumps(fields)
        if cmd.response:
            self._topics[addr][cmd.code].log(encoded, t)
        key = (addr, cmd.code, record[6])
        template = self._templates.get(key)
        if template is None:
            frame = _frame(record, t)
            frame.update(command=cmd.name, kind="response", check_ok=True)
            template = self._templates[key] = _Template(frame, self._dumps, self._fragment)
        wire_ns = t - record[0]
        wire = self._wire_times.get(wire_ns)
        if wire is None:
            wire = self._wire_times[wire_ns] = self.rec.dumps(wire_ns / 1000.0)
        return template.fill(record[4], encoded, wire)

    def _failed(self, record: WireRecord, t: int, cmd: protocol.Command, kind: str,
                check_ok: bool, error: str) -> bytes:
        frame = _frame(record, t)
        frame.update(command=cmd.name, kind=kind, check_ok=check_ok, error=error)
        return self._dumps(frame)
    def _adc(self, record: WireRecord, frame: dict[str, Any], t: int) -> None:
        data = record[4]
        if not record[3]:
            sel = CHANNEL_BY_CODE.get((data[-1] >> CMD_CHANNEL_SHIFT) & 0b111)
            self._adc_channel = sel.index if sel is not None else 0  # as the chip does
            frame.update(kind="adc_command", command="AS1540_CONVERT", check_ok=None,
                         fields={"channel": self._adc_channel})
            return
        if len(data) < 2:
            return
        code = ((data[0] & 0x0F) << 8) | data[1]
        ch = self._adc_channel
        frame.update(kind="adc_result", command="AS1540_CONVERT",
                     fields={"channel": ch, "code": min(code, FULL_SCALE)})
        if ch == 0:
            self._sweep = {}
        self._sweep[ch] = code
        if ch == 3 and len(self._sweep) == 4:
            self._battery(t)

    def _battery(self, t: int) -> None:
        vref = self._vref_v
        tap1, tap2, pack, logic = (AS1540.code_to_input_v(self._sweep[c], c, vref) for c in range(4))
        self.rec.log(BATTERY_TOPIC, {
            "codes": [self._sweep[c] for c in range(4)],
            "cells_v": [tap1, tap2 - tap1, pack - tap2], "pack_v": pack, "logic_v": logic,
        }, t)
        self._sweep = {}


def _frame(record: WireRecord, t: int) -> dict[str, Any]:
    """A message's frame before decoding (the topic's keys in the schema's order)."""
    return {"address": record[2], "direction": "read" if record[3] else "write",
            "acked": record[5], "repeated_start": record[6],
            "raw": record[4].hex(), "command": None, "kind": "unknown", "check_ok": None,
            "error": None, "fields": _NO_FIELDS, "wire_time_us": (t - record[0]) / 1000.0}


def _checks(fr: protocol.Framing, data: bytes) -> tuple[protocol.FrameCheck, protocol.FrameCheck]:
    """The checks of a request to a module of framing ``fr`` and of its answer: the
    module's own, but version 1's for the discovery IDENTIFY a version 2 module takes
    in version 1 (``protocol.Framing.validate``'s rule)."""
    if (fr.version >= 2 and data[0] == _IDENTIFY_CODE
            and not protocol.check_matches(data, fr.request)
            and protocol.check_matches(data, protocol.checksum)):
        return protocol.checksum, protocol.checksum
    return fr.request, fr.response


def _error_name(code: int) -> str:
    try:
        return protocol.ErrorCode(code).name
    except ValueError:
        return f"0x{code:02X}"
