"""The host bus as decoded frames, and the readings the host got out of them.

Two halves. ``BusFrames`` is a bus observer in the robot's process: it gets each
transaction once, after it ended and after every tap (faults included), so what
it passes on is what the host received, and it leaves the bus its fast path; it
only hands the transaction's messages, as plain tuples, to the recording's feed
(and runs ``before_log``). ``FrameDecoder`` runs in the recording's writer (a
worker process by default): each message becomes one ``/bus/frames`` record
(command, fields, check ok); every successful exchange also goes to the topic of
its command, ``/host/<module>/<command>``, with the fields the host decoded (the
same ``protocol.parse_response``), and every four-channel sweep of the AS1540 to
``/host/battery``. It costs the host nothing and needs no hook in host code: it
works the same for an in-process host (``run``) and for a program on
``/dev/i2c-1`` (``serve``).

A request's frame is a function of its bytes and timing, and the host sends the
same few requests over and over, so each distinct one is decoded and encoded
once; a response's fields are encoded once for both of its topics.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Final

import protocol
from emulator.bus import BusObserver, I2CBus, MessageRecord
from emulator.chips.as1540 import AS1540, CHANNEL_BY_CODE, CMD_CHANNEL_SHIFT, FULL_SCALE
from emulator.recording import schemas
from emulator.recording.feed import Feed, WireRecord
from emulator.recording.recorder import Recorder

FRAMES_TOPIC: Final = "/bus/frames"
BATTERY_TOPIC: Final = "/host/battery"
_REQUEST_CACHE_MAX: Final = 256
_IDENTIFY_CODE: Final = protocol.command("IDENTIFY").code  # the discovery request (protocol v2)
_NO_FIELDS: Final[dict[str, Any]] = {}
# a request decoded: its frame, the pending (command, answer check) or None, and the
# topic and encoded fields of a setting (None, b"" for the others)
_Request = tuple[bytes, tuple[protocol.Command, protocol.FrameCheck] | None, str | None, bytes]


def command_topic(module: protocol.Module, cmd: protocol.Command) -> str:
    """A response's fields, or a request's for a command that answers nothing."""
    return f"/host/{module.value}/{cmd.name.lower()}"


def frames_config(framings: Mapping[int, protocol.Framing] | None = None,
                  as1540: AS1540 | None = None) -> dict[str, Any]:
    """What ``FrameDecoder`` needs to know of the robot, as plain data for the writer:
    each module's protocol version by address, the AS1540's address and VREF."""
    return {"versions": {addr: fr.version for addr, fr in (framings or {}).items()},
            "as1540": None if as1540 is None else (as1540.address, as1540.vref_v)}


class BusFrames(BusObserver):
    """Feeds the host bus's messages to ``feed``; ``before_log(t_ns)`` runs before each
    transaction is kept (the host's counters change between transactions, never inside one)."""

    def __init__(self, feed: Feed, *, as1540: AS1540 | None = None,
                 before_log: Callable[[int], None] | None = None,
                 framings: Mapping[int, protocol.Framing] | None = None) -> None:
        """``framings``: each module's framing by address (version 1 where not given)."""
        self.feed = feed
        self.before_log = before_log
        self._bus: I2CBus | None = None
        feed.frames_config(frames_config(framings, as1540))

    def attach(self, bus: I2CBus) -> BusFrames:
        bus.add_observer(self)
        self._bus = bus
        return self

    def close(self) -> None:
        if self._bus is not None:
            self._bus.remove_observer(self)
            self._bus = None

    def on_transaction(self, bus: I2CBus, records: list[MessageRecord]) -> None:
        # the hot path (every host transfer): packed, decoded in the writer
        if self.before_log is not None:
            self.before_log(records[0].end_ns)
        self.feed.transaction(records)


class FrameDecoder:
    """Decodes the host bus's messages into ``rec``, in bus order, at their own times."""

    def __init__(self, rec: Recorder, config: Mapping[str, Any]) -> None:
        """``config``: ``frames_config()``'s (protocol versions, the AS1540)."""
        self.rec = rec
        self.modules = {addr: m for m, addr in protocol.MODULE_ADDRESS.items()}
        self._tables = {addr: protocol.commands_of(m) for addr, m in self.modules.items()}
        self._topics = {addr: {code: command_topic(self.modules[addr], cmd)
                               for code, cmd in table.items()}
                        for addr, table in self._tables.items()}
        versions: Mapping[int, int] = config.get("versions") or {}
        self._framings = {addr: protocol.framing(int(versions.get(addr, 1)), addr)
                          for addr in self.modules}
        # per address: the command asked and the check its answer is framed with
        self._pending: dict[int, tuple[protocol.Command, protocol.FrameCheck]] = {}
        # decoded requests by (address, bytes, repeated START, wire time)
        self._requests: dict[tuple[int, bytes, bool, int], _Request] = {}
        adc = config.get("as1540")
        self._adc_addr: int | None = None if adc is None else int(adc[0])
        self._vref_v = 0.0 if adc is None else float(adc[1])
        self._adc_channel = 0
        self._sweep: dict[int, int] = {}
        rec.json_channel(FRAMES_TOPIC, schemas.FRAME)
        for addr, table in self._tables.items():
            for cmd in table.values():
                module = self.modules[addr]
                if cmd.response:
                    rec.json_channel(command_topic(module, cmd),
                                     schemas.command_schema(cmd, "response"))
                elif cmd.request:  # a setting (SET_SPEED...): what the host asked for
                    rec.json_channel(command_topic(module, cmd), schemas.command_schema(cmd, "request"))
        if adc is not None:
            rec.json_channel(BATTERY_TOPIC, schemas.BATTERY)
        self._log_frame = rec.writer(FRAMES_TOPIC)
        self._dumps = rec.encode
        self._fragment = rec.fragment

    def decode(self, records: list[WireRecord]) -> None:
        """Bus messages in bus order (``feed.WireRecord``s, ``feed.unpack_wire``'s)."""
        dumps, log_frame, tables = self._dumps, self._log_frame, self._tables
        for record in records:
            t = record[1]
            addr = record[2]
            data = record[4]
            if addr in tables and record[5] and data:
                if record[3]:
                    log_frame(self._response(record, t), t)
                else:
                    log_frame(self._request(record, t), t)
                continue
            frame = _frame(record, t)
            if not record[5]:
                frame["kind"] = "probe" if not data else "unknown"
                frame["error"] = "NACK"
            elif not data:
                frame["kind"] = "probe"
            elif addr == self._adc_addr:
                self._adc(record, frame, t)
            log_frame(dumps(frame), t)
        self.rec.counts[FRAMES_TOPIC] += len(records)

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
            self.rec.log_bytes(topic, fields, t)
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
        frame = _frame(record, t)
        frame["kind"] = "response"
        pending = self._pending.get(addr)
        if pending is None:
            return self._dumps(frame)
        cmd, answer = pending
        frame["command"] = cmd.name
        try:
            fields = protocol.parse_response(cmd, record[4], answer)
        except protocol.FrameError as e:
            frame["check_ok"], frame["error"] = False, str(e)
            return self._dumps(frame)
        except protocol.ProtocolError as e:
            frame["kind"], frame["check_ok"] = "error", True
            frame["error"] = _error_name(int(e.code))
            return self._dumps(frame)
        encoded = self._dumps(fields)
        frame["check_ok"], frame["fields"] = True, self._fragment(encoded)
        if cmd.response:
            self.rec.log_bytes(self._topics[addr][cmd.code], encoded, t)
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
