"""The link's rules for one module address, free of I/O (``host.link`` has the exchange).

``LinkRules.rules()`` is a generator that is sent ``(command name, fields)`` and yields
I/O actions - ``(WRITE, frame)``, ``(READ, n)``, ``(SLEEP, seconds)`` - then
``(DONE, result)``; it is sent each action's result (``None``, the bytes read, ``None``);
an ``OSError`` of the bus is thrown into it. Both drivers (``host.link_client``,
``host.aio.link``) make the usual exchange - one write, the ready time, one read whose
answer passes - without the generator (``LinkRules.first_try`` and ``first_answer``,
still free of I/O), and hand anything else to it as ``(name, fields, raw)``: the rules go
on from that first answer exactly as if they had read it themselves.
"""

from __future__ import annotations

import errno
from collections import Counter
from collections.abc import Callable, Generator
from dataclasses import dataclass, field, fields
from typing import Any, Final, Protocol

from smbus2 import i2c_msg

import protocol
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
