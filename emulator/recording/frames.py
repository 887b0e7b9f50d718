"""The host bus as decoded frames, and the readings the host got out of them.

A bus observer: it gets each transaction once, after it ended and after every
tap (faults included), so what it decodes is what the host received, and it
leaves the bus its fast path. Each message becomes one ``/bus/frames`` record
(command, fields, check ok); every successful exchange also goes to the topic
of its command, ``/host/<module>/<command>``, with the fields the host decoded
(the same ``protocol.parse_response``), and every four-channel sweep of the
AS1540 to ``/host/battery``. It costs the host nothing and needs no hook in
host code: it works the same for an in-process host (``run``) and for a program
on ``/dev/i2c-1`` (``serve``).

The observer only keeps the transaction's records (and runs ``before_log``);
``flush()`` decodes the records held and logs them in bus order at their own
times. It runs every ``flush_every`` messages, before each truth sample and at
``close()``. A request's frame is a function of its bytes and timing, and the
host sends the same few requests over and over, so each distinct one is
decoded and encoded once; a response's fields are encoded once for both of
its topics.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Final

import protocol
from emulator.bus import BusObserver, I2CBus, MessageRecord
from emulator.chips.as1540 import AS1540, CHANNEL_BY_CODE, CMD_CHANNEL_SHIFT, FULL_SCALE
from emulator.recording import schemas
from emulator.recording.recorder import Recorder

FRAMES_TOPIC: Final = "/bus/frames"
BATTERY_TOPIC: Final = "/host/battery"
_REQUEST_CACHE_MAX: Final = 256
_IDENTIFY_CODE: Final = protocol.command("IDENTIFY").code  # the discovery request (protocol v2)
# messages held by the observer before they are decoded and logged; the truth sampler flushes
# too (25 times a simulated second), so a live viewer sees the frames within 40 ms
FLUSH_EVERY: Final = 512
_NO_FIELDS: Final[dict[str, Any]] = {}
# a request decoded: its frame, the pending (command, answer check) or None, and the
# topic and encoded fields of a setting (None, b"" for the others)
_Request = tuple[bytes, tuple[protocol.Command, protocol.FrameCheck] | None, str | None, bytes]


def command_topic(module: protocol.Module, cmd: protocol.Command) -> str:
    """A response's fields, or a request's for a command that answers nothing."""
    return f"/host/{module.value}/{cmd.name.lower()}"


class BusFrames(BusObserver):
    """Decodes the host bus into ``rec``; ``before_log(t_ns)`` runs before each transaction
    is kept (the host's counters change between transactions, never inside one)."""

    def __init__(self, rec: Recorder, *, as1540: AS1540 | None = None,
                 before_log: Callable[[int], None] | None = None,
                 framings: Mapping[int, protocol.Framing] | None = None,
                 flush_every: int = FLUSH_EVERY) -> None:
        """``framings``: each module's framing by address (version 1 where not given);
        ``flush_every``: messages held before they are decoded and logged."""
        self.rec = rec
        self.flush_every = flush_every
        self.before_log = before_log
        self.modules = {addr: m for m, addr in protocol.MODULE_ADDRESS.items()}
        self._tables = {addr: protocol.commands_of(m) for addr, m in self.modules.items()}
        self._topics = {addr: {code: command_topic(self.modules[addr], cmd)
                               for code, cmd in table.items()}
                        for addr, table in self._tables.items()}
        self._framings = {addr: (framings or {}).get(addr, protocol.framing(1, addr))
                          for addr in self.modules}
        # per address: the command asked and the check its answer is framed with
        self._pending: dict[int, tuple[protocol.Command, protocol.FrameCheck]] = {}
        # decoded requests by (address, bytes, repeated START, wire time)
        self._requests: dict[tuple[int, bytes, bool, int], _Request] = {}
        self.as1540 = as1540
        self._adc_channel = 0
        self._sweep: dict[int, int] = {}
        self._bus: I2CBus | None = None
        self._batch: list[MessageRecord] = []
        rec.json_channel(FRAMES_TOPIC, schemas.FRAME)
        for addr, table in self._tables.items():
            for cmd in table.values():
                module = self.modules[addr]
                if cmd.response:
                    rec.json_channel(command_topic(module, cmd),
                                     schemas.command_schema(cmd, "response"))
                elif cmd.request:  # a setting (SET_SPEED...): what the host asked for
                    rec.json_channel(command_topic(module, cmd), schemas.command_schema(cmd, "request"))
        if as1540 is not None:
            rec.json_channel(BATTERY_TOPIC, schemas.BATTERY)
        self._log_frame = rec.writer(FRAMES_TOPIC)
        self._dumps = rec.encode
        self._fragment = rec.fragment

    def attach(self, bus: I2CBus) -> BusFrames:
        bus.add_observer(self)
        self._bus = bus
        return self

    def close(self) -> None:
        self.flush()
        if self._bus is not None:
            self._bus.remove_observer(self)
            self._bus = None

    # -- the observer --------------------------------------------------------------------
    def on_transaction(self, bus: I2CBus, records: list[MessageRecord]) -> None:
        # the hot path (every host transfer): keep the records, decode later in a batch
        if self.before_log is not None:
            self.before_log(records[0].end_ns)
        batch = self._batch
        batch.extend(records)
        if len(batch) >= self.flush_every:
            self.flush()

    def flush(self) -> None:
        """Decode and log the messages held so far, in bus order, at their own times."""
        batch = self._batch
        if not batch:
            return
        self._batch = []
        dumps, log_frame, tables = self._dumps, self._log_frame, self._tables
        adc_addr = self.as1540.address if self.as1540 is not None else None
        for record in batch:
            t = record.end_ns
            addr = record.addr
            if addr in tables and record.acked and record.data:
                if record.read:
                    log_frame(self._response(record, t), t)
                else:
                    log_frame(self._request(record, t), t)
                continue
            frame = _frame(record, t)
            if not record.acked:
                frame["kind"] = "probe" if not record.data else "unknown"
                frame["error"] = "NACK"
            elif not record.data:
                frame["kind"] = "probe"
            elif addr == adc_addr:
                self._adc(record, frame, t)
            log_frame(dumps(frame), t)
        rec = self.rec
        rec.counts[FRAMES_TOPIC] += len(batch)
        rec.last_ns = max(rec.last_ns, batch[-1].end_ns)

    def _request(self, record: MessageRecord, t: int) -> bytes:
        """A request's frame, encoded; the command it asks is now pending at its address."""
        addr, data = record.addr, record.data
        key = (addr, data, record.repeated_start, t - record.start_ns)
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

    def _decode_request(self, record: MessageRecord, t: int) -> _Request:
        addr, data = record.addr, record.data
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

    def _response(self, record: MessageRecord, t: int) -> bytes:
        addr = record.addr
        frame = _frame(record, t)
        frame["kind"] = "response"
        pending = self._pending.get(addr)
        if pending is None:
            return self._dumps(frame)
        cmd, answer = pending
        frame["command"] = cmd.name
        try:
            fields = protocol.parse_response(cmd, record.data, answer)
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

    def _adc(self, record: MessageRecord, frame: dict[str, Any], t: int) -> None:
        data = record.data
        if not record.read:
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
        assert self.as1540 is not None
        vref = self.as1540.vref_v
        tap1, tap2, pack, logic = (AS1540.code_to_input_v(self._sweep[c], c, vref) for c in range(4))
        self.rec.log(BATTERY_TOPIC, {
            "codes": [self._sweep[c] for c in range(4)],
            "cells_v": [tap1, tap2 - tap1, pack - tap2], "pack_v": pack, "logic_v": logic,
        }, t)
        self._sweep = {}


def _frame(record: MessageRecord, t: int) -> dict[str, Any]:
    """A message's frame before decoding (the topic's keys in the schema's order)."""
    data = record.data
    return {"address": record.addr, "direction": "read" if record.read else "write",
            "acked": record.acked, "repeated_start": record.repeated_start,
            "raw": data.hex(), "command": None, "kind": "unknown", "check_ok": None,
            "error": None, "fields": _NO_FIELDS, "wire_time_us": (t - record.start_ns) / 1000.0}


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
