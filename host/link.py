"""Protocol client: one request/response exchange with a module over any smbus2-compatible bus.

Exchange (protocol-v1.md section 3), as done here:

1. write the request frame in one I2C write message (its own ``i2c_rdwr``);
2. wait the command's ready time on the clock (50 us, 5 ms for SET_IMU_CONFIG);
3. read ``max(response_size + 3, 4)`` bytes in one read message (an error
   response is 4 bytes, longer than a data-less success);
4. validate. A frame the checksum or the framing rejects is **re-read**, never
   re-sent: the module keeps its answer until the next request, and resending
   would execute the command twice. BUSY is re-read after a short pause. A
   module that reports BAD_CHECKSUM or BAD_LENGTH received a corrupted
   request, which changed no state, so that request is re-sent (bounded). So
   is one answered by an error frame for *another* CODE (the request's CODE
   byte was hit), once a second read of it has shown the module really holds it.

Version (protocol-v2.md section 2): a module speaks version 1 (popcount CHK) or 2
(CRC-8 over the address byte and the frame), fixed by its build. The rules find out
by discovery: the first exchanges with a module whose version is unknown are version
1 IDENTIFYs (the call itself when it is IDENTIFY, as ``ModuleDriver.start`` makes it),
until two answers agree (only the popcount guards them), and their ``protocol`` field
decides how every later frame is built and checked (``host.link_discovery``). The
version is remembered across the module's reboots (its build did not change). When
every try of a request comes back BAD_CHECKSUM, the version may be wrong (a
corrupted discovery answer, a swapped module): the rules discover again and, if the
version changed, send the request once more in the new framing. So do re-reads used
up: a module's answers in the other version fail the check every time.

Confirm read (``host.link_confirm``): a version 2 answer with pairs of bits the CRC
cannot see (``host.crc_blind``: GET_ENCODERS, GET_PROXIMITY, GET_AMBIENT) is taken
only once a second read of its first bytes agrees.

Write and read are separate ``i2c_rdwr`` calls so the host waits the ready
time itself; that works at 100 and 400 kHz alike, where a combined write+read
would get BUSY at 400 kHz (protocol-v1.md section 7).

The rules are written once, without I/O (the h11 way): ``LinkRules.rules()``
is a generator that is sent ``(command name, fields)`` and yields I/O actions -
``(WRITE, frame)``, ``(READ, n)``, ``(SLEEP, seconds)`` - then ``(DONE, result)``;
it is sent each action's result (``None``, the bytes read, ``None``); an
``OSError`` of the bus is thrown into it. Two thin drivers
run it: ``ProtocolClient`` here (a blocking bus and a clock, a subclass) and
``host.aio.AsyncProtocolClient`` (the ready-time waits are ``await asyncio.sleep``;
it holds a ``LinkRules``, so the compiled rules need no interpreted subclasses).
Both make the usual exchange - one write, the ready time, one read whose answer
passes - without the generator (``LinkRules.first_try`` and ``first_answer``, still
free of I/O), and hand anything else to it as ``(name, fields, raw)``: the rules go on
from that first answer exactly as if they had read it themselves.

Errors: ``NoAcknowledge`` (the address was not acknowledged: module absent,
unpowered or booting), ``ModuleError`` (an error response that reached the
caller, with its code), ``RetriesExhausted`` (re-reads, BUSY retries or resends
used up). All are ``LinkError``. ``LinkStats`` counts every retry and error.
"""

from __future__ import annotations

import errno
from collections import Counter
from collections.abc import Callable, Generator
from dataclasses import dataclass, field, fields
from typing import Any, Final, Protocol

from smbus2 import i2c_msg

import protocol
from host.clock import Clock
from host.crc_blind import confirm_table
from host.errors import (
    LinkError,
    ModuleError,
    NoAcknowledge,
    RetriesExhausted,
    UnsupportedVersion,
    error_label,
)
from host.link_confirm import confirmed
from host.link_discovery import WrongVersion as _WrongVersion
from host.link_discovery import discover
from host.messages import MessageCache

ERROR_RESPONSE_LEN: Final = 4  # CODE|0x80, LEN=1, error byte, CHK

# I/O actions the rules yield; ints compare fastest in the drivers' loops
WRITE: Final = 0  # arg: the frame (bytes); result: None
READ: Final = 1  # arg: the length to read; result: the bytes read
SLEEP: Final = 2  # arg: seconds to wait; result: None
DONE: Final = 3  # arg: the decoded response fields of the command (None before the first)

Action = tuple[int, Any]
Exchange = Generator[Action, Any, dict[str, Any]]
Rules = Generator[Action, Any, None]


class Bus(Protocol):
    """The part of ``smbus2.SMBus`` the host uses."""

    def i2c_rdwr(self, *i2c_msgs: i2c_msg) -> None: ...

    def close(self) -> None: ...


@dataclass
class LinkStats:
    calls: int = 0
    ok: int = 0
    rereads: int = 0  # responses rejected by checksum/framing and read again
    busy_retries: int = 0
    resends: int = 0  # requests the module reported as corrupted, sent again
    nacks: int = 0
    module_errors: int = 0  # ModuleErrors raised to the caller (not those a resend recovered)
    exhausted: int = 0  # RetriesExhausted raised to the caller
    version: int = 0  # the protocol version the module speaks, as discovered (0: not yet)
    discoveries: int = 0  # version 1 IDENTIFY exchanges that set the module's version
    rediscoveries: int = 0  # of those, the ones every-request-BAD_CHECKSUM triggered
    confirm_reads: int = 0  # prefix re-reads of v2 answers the CRC cannot fully guard (link_confirm)
    unconfirmed: int = 0  # answers that passed the check but a confirm read or a second
    # discovery answer contradicted: rejected and read again (note_rejected)
    errors_by_code: Counter[str] = field(default_factory=Counter)  # of module_errors

    def as_dict(self) -> dict[str, Any]:
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "errors_by_code"}
        d["errors_by_code"] = dict(self.errors_by_code)
        return d


_RESEND_CODES: Final = {protocol.ErrorCode.BAD_CHECKSUM, protocol.ErrorCode.BAD_LENGTH}


def _foreign_error(raw: bytes, code: int, check: protocol.FrameCheck) -> tuple[int, int] | None:
    """(CODE, error) if ``raw`` is a valid error frame for some other CODE, else None."""
    try:
        rcode, data = protocol.decode_frame(protocol.split_read(raw), check)
    except protocol.FrameError:
        return None
    if rcode & 0x80 and len(data) == 1 and rcode != (code | 0x80):
        return rcode, data[0]
    return None


class LinkRules:
    """The link's rules for one module address, free of I/O: see ``exchange``."""

    def __init__(
        self,
        address: int,
        *,
        max_rereads: int = 3,
        max_busy_retries: int = 20,
        busy_retry_s: float = 100e-6,
        max_resends: int = 2,
        version: int | None = None,
        max_read_resends: int = 5,
    ) -> None:
        """``version`` None: discover it (protocol-v2.md section 2); 1 or 2: the module's, known.
        ``max_read_resends``: the resend budget of a command that answers data (IDENTIFY, the
        GET_ commands): it changes nothing, so sending it again is always safe, and each try
        costs ~1 ms of a 10 ms tick."""
        self.address = address
        self.max_rereads = max_rereads
        self.max_busy_retries = max_busy_retries
        self.busy_retry_s = busy_retry_s
        self.max_resends = max_resends
        self.max_read_resends = max_read_resends
        self.stats = LinkStats()
        self._gen: Rules | None = None  # the drivers' running rules generator
        self._commands: dict[str, tuple[protocol.Command, int, bytes | None]] = {}
        self._frames: dict[tuple[object, ...], bytes] = {}  # see _frame
        self.framing: protocol.Framing | None = None
        self._confirm_len: dict[int, int] = {}  # CODE -> prefix a confirm read covers (v2 only)
        self.on_rejected: list[Callable[[str, dict[str, Any], bool], None]] = []
        """Told of every answer that passed the link's check and was then rejected (by the
        link's confirm read or discovery, or by a driver's plausibility rule)."""
        if version is not None:
            self._set_version(version)

    @property
    def version(self) -> int | None:
        """The protocol version the module speaks; None until discovery."""
        return self.framing.version if self.framing is not None else None

    def _set_version(self, version: int) -> None:
        if version not in protocol.PROTOCOL_VERSIONS:
            raise UnsupportedVersion(self.address, version)
        self.stats.version = version
        if self.framing is None or self.framing.version != version:
            self.framing = protocol.framing(version, self.address)
            self._commands.clear()  # their prebuilt frames carry the old check
            self._frames.clear()
            self._confirm_len = confirm_table() if version >= 2 else {}

    def note_rejected(self, command: str, fields: dict[str, Any], gave_up: bool = False) -> None:
        """An answer of ``command`` that passed the frame check is not used: tell the listeners.
        ``gave_up``: not found wrong, but the exchange ended before any answer was confirmed."""
        for hook in self.on_rejected:
            hook(command, fields, gave_up)

    def rules(self) -> Rules:
        """The link's rules as one long-lived generator of I/O actions.

        Started with ``next()``, it yields ``(DONE, None)``; send it ``(name, fields)``
        and it yields the command's I/O actions, then ``(DONE, response fields)``, ready
        for the next command. ``(name, fields, raw)`` continues a first try the driver
        made (``first_try``) from its answer ``raw``. An error it raises (``LinkError``, a bad field's
        ``ValueError``, a bus ``OSError``) ends it: the driver starts a new one, as it
        must when it abandons an exchange half-way (a cancelled task). Long-lived
        because the drivers run it for every command, ~300 a second on the robot: a
        generator per command and its StopIteration cost a fifth of a round trip."""
        result: Any = None
        while True:
            request = yield DONE, result
            first: bytes | None = request[2] if len(request) > 2 else None
            result = yield from self._exchange(request[0], request[1], first)

    def first_try(self, name: str, fields: dict[str, Any]) -> tuple[protocol.Command, int, bytes] | None:
        """The first try of an exchange, for a driver to make without the rules generator.

        Most exchanges are one write, the ready time and one read whose answer passes:
        a generator for them costs more than the bus. So when the module's version is
        known and no confirm read applies, this gives (command, read length, request
        frame), counted as a call: the driver writes the frame, waits the command's
        ``ready_time_s``, reads, and hands the bytes to ``first_answer``; an ``OSError``
        of the bus goes through ``bus_error``. None: send ``(name, fields)`` to the
        rules generator instead. A bad field raises here, before any I/O."""
        framing = self.framing
        if framing is None or (name == "IDENTIFY" and not fields and framing.version == 1):
            return None  # discovery, or an IDENTIFY the discovery rules take (_exchange)
        cmd, read_len, frame = self._frame(name, fields)
        if cmd.code in self._confirm_len:
            return None
        self.stats.calls += 1
        return cmd, read_len, frame

    def first_answer(self, cmd: protocol.Command, raw: bytes) -> dict[str, Any] | None:
        """The decoded answer of a first try (``first_try``) that the rules take as it is;
        None: the rules go on from there - send ``(name, fields, raw)`` to the rules
        generator, which re-reads, retries or resends exactly as if it had made the try."""
        values = self.first_values(cmd, raw)
        return None if values is None else cmd.response_layout.from_values(values)

    def first_values(self, cmd: protocol.Command, raw: bytes) -> tuple[Any, ...] | None:
        """``first_answer`` as the response's values in the packed order (``Layout.values``)."""
        assert self.framing is not None
        try:
            result = protocol.parse_response_values(cmd, raw, self.framing.response)
        except (protocol.FrameError, protocol.ProtocolError):
            return None
        self.stats.ok += 1
        return result

    def bus_error(self, exc: OSError, cmd: protocol.Command, during: str) -> OSError | LinkError:
        """What a first try's bus error (``during`` the "request" or the "response") raises,
        as the rules would: ``NoAcknowledge`` (counted) for a NACK, else the error itself."""
        return self._os_error(exc, cmd.name, during)

    def _exchange(self, name: str, fields: dict[str, Any], first: bytes | None = None) -> Exchange:
        """One command; ``first``: the answer of its first try, made by the driver
        (``first_try``: counted, version known, no confirm read)."""
        if first is not None:
            cmd, read_len, frame = self._frame(name, fields)
            result = yield from self._transacted(cmd, frame, read_len, name, fields, first)
            self.stats.ok += 1
            return result
        if name == "IDENTIFY" and not fields and (self.framing is None or self.framing.version == 1):
            # the call is the discovery, or asks the same in version 1: a popcount-guarded
            # answer, taken when two agree (host.link_discovery)
            self.stats.calls += 1
            ident = yield from self._discover(name, "")
            self.stats.ok += 1
            return ident
        if self.framing is None:
            protocol.request(name, **fields)  # a bad field raises here, before any I/O
            yield from self._discover(name, "")
        cmd, read_len, frame = self._frame(name, fields)
        self.stats.calls += 1
        result = yield from self._transacted(cmd, frame, read_len, name, fields, None)
        self.stats.ok += 1
        return result

    def _transacted(self, cmd: protocol.Command, frame: bytes, read_len: int, name: str,
                    fields: dict[str, Any], first: bytes | None) -> Exchange:
        """The exchange of a counted call after any discovery: transaction, a rediscovery
        if every try looked like the wrong version, the confirm read."""
        try:
            result = yield from self._transact(cmd, frame, read_len, self._check(), first)
        except _WrongVersion as exc:
            before = self.version
            self.stats.rediscoveries += 1
            yield from self._discover(name, exc.reason + "; ")
            if self.version == before and not cmd.response_size:
                # the line is bad, not the version; a command that answers data changes
                # nothing, so only it may be sent once more (the tries may have executed)
                self.stats.exhausted += 1
                raise RetriesExhausted(self.address, cmd.name, exc.reason) from None
            cmd, read_len, frame = self._frame(name, fields)
            try:
                result = yield from self._transact(cmd, frame, read_len, self._check(), None)
            except _WrongVersion as again:
                self.stats.exhausted += 1
                raise RetriesExhausted(self.address, cmd.name, again.reason) from None
        if cmd.code in self._confirm_len:  # an answer with pairs of bits the CRC cannot see
            result = yield from confirmed(self, cmd, result, read_len,
                                          self._confirm_len[cmd.code], self._check())
        return result

    def _check(self) -> protocol.FrameCheck:
        assert self.framing is not None
        return self.framing.response

    def _frame(self, name: str, fields: dict[str, Any]) -> tuple[protocol.Command, int, bytes]:
        """The command, its read length and its request frame in the module's version."""
        assert self.framing is not None
        check = self.framing.request
        entry = self._commands.get(name)
        if entry is None:
            c = protocol.command(name)
            # a command without request fields has one frame: built once (most reads are such)
            plain = protocol.request(c, check=check) if c.request_size == 0 else None
            entry = self._commands[name] = (c, max(c.response_size + 3, ERROR_RESPONSE_LEN), plain)
        cmd, read_len, plain = entry
        if plain is not None and not fields:
            return cmd, read_len, plain
        # the same few integer fields again and again (GET_IMU unit 0, ~100 a second): the
        # frame they gave before; lists (speeds) are built each time. The key is flat
        # (name, field, value, field, value...): a nested tuple costs more to build and hash
        parts: list[object] = [name]
        ints = True
        for k, v in fields.items():
            if type(v) is not int:
                ints = False
                break
            parts.append(k)
            parts.append(v)
        key: tuple[object, ...] | None = None
        if ints:
            key = tuple(parts)
            frame = self._frames.get(key)
            if frame is not None:
                return cmd, read_len, frame
        # a bad field raises here, before any I/O
        frame = protocol.build_request(cmd, fields, check)
        if key is not None:
            if len(self._frames) >= 64:
                self._frames.clear()
            self._frames[key] = frame
        return cmd, read_len, frame

    def _discover(self, name: str, why: str) -> Exchange:
        """Version discovery ahead of command ``name`` (``host.link_discovery``)."""
        return (yield from discover(self, name, why))

    def _transact(
        self, cmd: protocol.Command, frame: bytes, read_len: int, check: protocol.FrameCheck,
        first: bytes | None = None,
    ) -> Exchange:
        """One request, re-read and re-sent as the rules say, answers checked by ``check``;
        ``first``: the request was written and this read already (``first_try``)."""
        stats = self.stats
        parse = protocol.parse_response
        resends = 0
        all_bad_checksum = True
        while True:  # one request sent
            if first is None:
                try:
                    yield WRITE, frame
                except OSError as exc:
                    raise self._os_error(exc, cmd.name, "request") from None
                yield SLEEP, cmd.ready_time_s
            rereads = busy = 0
            foreign_seen: list[tuple[int, int]] = []
            rejected = 0  # the error code if the module rejected this request unexecuted
            while True:  # one response read
                if first is not None:
                    raw, first = first, None
                else:
                    try:
                        raw = yield READ, read_len
                    except OSError as exc:
                        raise self._os_error(exc, cmd.name, "response") from None
                try:
                    result = parse(cmd, raw, check)
                except protocol.FrameError as exc:
                    foreign = _foreign_error(raw, cmd.code, check)
                    if foreign is not None and foreign in foreign_seen:
                        # the same well-formed error for another CODE, twice: the module really
                        # holds it, so our request arrived garbled (and was rejected unexecuted)
                        rejected = foreign[1]
                        break
                    if foreign is not None:
                        foreign_seen.append(foreign)
                    # corrupted on the way back: the module still holds the answer
                    if rereads >= self.max_rereads:
                        # what a module answers in the other version looks corrupted, every time
                        raise _WrongVersion(self.address, cmd.name,
                                            f"{rereads + 1} corrupted responses, last: {exc}") from None
                    rereads += 1
                    stats.rereads += 1
                    continue
                except protocol.ProtocolError as exc:
                    code = int(exc.code)
                    if code == protocol.ErrorCode.BUSY:
                        if busy >= self.max_busy_retries:
                            raise self._give_up(cmd, f"still BUSY after {busy + 1} reads") from None
                        busy += 1
                        stats.busy_retries += 1
                        yield SLEEP, self.busy_retry_s
                        continue
                    if code in _RESEND_CODES:
                        rejected = code
                        break
                    stats.module_errors += 1
                    stats.errors_by_code[error_label(code)] += 1
                    raise ModuleError(self.address, cmd.name, code) from None
                return result
            # the module rejected the request unexecuted: it may be sent again
            all_bad_checksum = all_bad_checksum and rejected == protocol.ErrorCode.BAD_CHECKSUM
            if resends >= (self.max_read_resends if cmd.response_size else self.max_resends):
                if all_bad_checksum:
                    raise _WrongVersion(self.address, cmd.name, f"request rejected as corrupted "
                                        f"(BAD_CHECKSUM) {resends + 1} times")
                raise self._give_up(
                    cmd, f"request rejected as corrupted ({error_label(rejected)}) {resends + 1} times"
                )
            resends += 1
            stats.resends += 1

    def _give_up(self, cmd: protocol.Command, reason: str) -> RetriesExhausted:
        self.stats.exhausted += 1
        return RetriesExhausted(self.address, cmd.name, reason)

    def _restart(self) -> Rules:
        """A fresh rules generator for a driver (at start, after an error or an abandoned call)."""
        gen = self._gen = self.rules()
        next(gen)
        return gen

    def _os_error(self, exc: OSError, command: str, during: str) -> OSError | LinkError:
        if exc.errno in (errno.EREMOTEIO, errno.ENXIO):
            self.stats.nacks += 1
            return NoAcknowledge(self.address, command, during)
        return exc


class ProtocolClient(LinkRules):
    """The blocking driver of ``LinkRules``: an smbus2-compatible bus and a clock."""

    def __init__(
        self,
        bus: Bus,
        address: int,
        clock: Clock,
        *,
        max_rereads: int = 3,
        max_busy_retries: int = 20,
        busy_retry_s: float = 100e-6,
        max_resends: int = 2,
        version: int | None = None,
        max_read_resends: int = 5,
    ) -> None:
        super().__init__(address, max_rereads=max_rereads, max_busy_retries=max_busy_retries,
                         busy_retry_s=busy_retry_s, max_resends=max_resends, version=version,
                         max_read_resends=max_read_resends)
        self.bus = bus
        self.clock = clock
        self._msgs = MessageCache(address)
        # the bound method, looked up once: two bus calls per command (a compiled call of
        # a method of a protocol-typed object looks it up and binds it every time)
        self._rdwr_bus = bus
        self._rdwr_fn: Callable[..., None] = bus.i2c_rdwr

    def _rdwr(self) -> Callable[..., None]:
        """``self.bus.i2c_rdwr``, bound again only when ``bus`` was replaced."""
        if self.bus is not self._rdwr_bus:
            self._rdwr_bus = self.bus
            self._rdwr_fn = self.bus.i2c_rdwr
        return self._rdwr_fn

    def call(self, name: str, **fields: Any) -> dict[str, Any]:
        """Send one command and return its decoded response fields."""
        return self.call_fields(name, fields)

    def call_fields(self, name: str, fields: dict[str, Any]) -> dict[str, Any]:
        """``call`` with the request fields as a dict (the drivers' way: a compiled call
        with ``**fields`` goes through the generic Python call)."""
        first = self._first_read(name, fields)
        if first is None:
            return self._by_rules((name, fields))
        cmd, raw = first
        answer = self.first_answer(cmd, raw)
        if answer is not None:
            return answer
        return self._by_rules((name, fields, raw))  # the rules take it from here

    def call_values(self, name: str, fields: dict[str, Any]) -> tuple[Any, ...]:
        """``call_fields`` with the response as its values in the packed order, arrays spread
        out (``protocol.Layout.values``): no dict, for the reads of every tick."""
        first = self._first_read(name, fields)
        if first is not None:
            values = self.first_values(first[0], first[1])
            if values is not None:
                return values
            result = self._by_rules((name, fields, first[1]))
        else:
            result = self._by_rules((name, fields))
        return tuple(protocol.command(name).response_layout.flatten(result))

    def _first_read(self, name: str, fields: dict[str, Any]) -> tuple[protocol.Command, bytes] | None:
        """The usual exchange's first try without the rules generator (``first_try``): the
        command and what was read; None when the rules make the exchange from the start."""
        first = self.first_try(name, fields)
        if first is None:
            return None
        rdwr = self._rdwr()
        msgs = self._msgs
        cmd, read_len, frame = first
        try:
            rdwr(msgs.write(frame))
        except OSError as exc:
            raise self.bus_error(exc, cmd, "request") from None
        self.clock.sleep(cmd.ready_time_s)
        try:
            rdwr(msgs.read(read_len))
        except OSError as exc:
            raise self.bus_error(exc, cmd, "response") from None
        return cmd, msgs.read_data(read_len)

    def _by_rules(self, request: tuple[Any, ...]) -> dict[str, Any]:
        """The exchange by the rules generator: ``(name, fields)``, or ``(name, fields, raw)``
        to go on from a first try's answer."""
        rdwr = self._rdwr()
        msgs = self._msgs
        gen = self._gen or self._restart()
        send = gen.send
        try:
            action, arg = send(request)
            while action != DONE:
                if action == SLEEP:
                    self.clock.sleep(arg)
                    action, arg = send(None)
                    continue
                msg = msgs.write(arg) if action == WRITE else msgs.read(arg)
                try:
                    rdwr(msg)
                except OSError as exc:
                    action, arg = gen.throw(exc)
                    continue
                action, arg = send(None if action == WRITE else msgs.read_data(arg))
        except BaseException:
            self._gen = None  # the rules ended, or this exchange was abandoned half-way
            raise
        result: dict[str, Any] = arg
        return result
