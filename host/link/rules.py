"""The link's rules for one module address, free of I/O (``host.link`` describes the exchange).

``LinkRules`` is a state machine a driver runs: ``start(name, fields)`` gives the first
I/O action of a command's exchange, ``step(result)`` the next one from the last action's
result, ``fail(exc)`` the next one after the last action's bus error; the last action is
``(DONE, answer)``, the command's named answer (``protocol.answers``). The actions are
``host.link.actions``'.

Most exchanges are one write, the ready time and one read whose answer passes, and a
generator for them costs more than the bus: so when the module's version is known and no
confirm read applies, the rules make that first try in a few fixed states. Anything else
- a first answer the check refused, BUSY, discovery, a confirm read - goes to the rules'
long-lived generator (``rules()``), which goes on from that first answer exactly as if it
had read it itself. A ``start`` before the last exchange was done (a driver that gave up
on it half-way, a cancelled task) drops that exchange's state.
"""

from __future__ import annotations

import errno
from collections.abc import Callable
from typing import Any, Final

import protocol
from host.errors import (
    LinkError,
    ModuleError,
    NoAcknowledge,
    RetriesExhausted,
    UnsupportedVersion,
    error_label,
)
from host.link.actions import DONE, READ, SLEEP, WRITE, Action, Exchange, Rules
from host.link.confirm import confirmed
from host.link.crc_blind import confirm_table
from host.link.discovery import WrongVersion, discover
from host.link.limits import LinkLimits
from host.link.stats import LinkStats
from protocol.answers import AnswerMaker, answer, maker

ERROR_RESPONSE_LEN: Final = 4  # CODE|0x80, LEN=1, error byte, CHK

# where an exchange is: the first try's states, then the generator's
_IDLE: Final = 0
_FIRST_WRITE: Final = 1  # the first try's request is being written
_FIRST_SLEEP: Final = 2  # its ready time is being waited
_FIRST_READ: Final = 3  # its answer is being read
_BY_RULES: Final = 4  # the rules generator has the exchange

_NO_FIELDS: Final[dict[str, Any]] = {}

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
    """The link's rules for one module address, free of I/O: see the module doc."""

    def __init__(self, address: int, limits: LinkLimits, version: int | None = None) -> None:
        """``version`` None: discover it (protocol-v2.md section 2); 1 or 2: the module's, known."""
        self.address = address
        self.limits = limits
        self.stats = LinkStats()
        self._gen: Rules | None = None  # the running rules generator
        self._state = _IDLE
        # the first try under way: its command, request, fields and read length
        self._cmd: protocol.Command | None = None
        self._maker: AnswerMaker | None = None
        self._name = ""
        self._fields: dict[str, Any] = _NO_FIELDS
        self._read_len = 0
        # name -> the command, its read length, its one frame if it has no request fields,
        # and how its answer is made
        self._commands: dict[str, tuple[protocol.Command, int, bytes | None, AnswerMaker]] = {}
        self._frames: dict[tuple[object, ...], bytes] = {}  # see _frame
        self.framing: protocol.Framing | None = None
        self._confirm_len: dict[int, int] = {}  # CODE -> prefix a confirm read covers (v2 only)
        self.on_rejected: list[Callable[[str, dict[str, Any], bool], None]] = []
        """Told of every answer that passed the link's check and was then rejected (by the
        link's confirm read or discovery, or by a driver's plausibility rule)."""
        if version is not None:
            self.set_version(version)

    @property
    def version(self) -> int | None:
        """The protocol version the module speaks; None until discovery."""
        return self.framing.version if self.framing is not None else None

    def set_version(self, version: int) -> None:
        """Frame every later exchange in ``version`` (discovery found it, or the caller knew)."""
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

    # -- the state machine a driver runs ---------------------------------------------
    def start(self, name: str, fields: dict[str, Any]) -> Action:
        """The first action of command ``name``'s exchange. A bad field raises here,
        before any I/O."""
        if self._state != _IDLE:
            self._gen = None  # the last exchange was abandoned half-way
            self._state = _IDLE
        framing = self.framing
        if framing is not None and not (name == "IDENTIFY" and not fields and framing.version == 1):
            cmd, read_len, frame = self._frame(name, fields)
            if cmd.code not in self._confirm_len:  # the first try, without the generator
                self.stats.calls += 1
                self._cmd = cmd
                self._maker = self._commands[name][3]
                self._name = name
                self._fields = fields
                self._read_len = read_len
                self._state = _FIRST_WRITE
                return WRITE, frame
        # discovery, an IDENTIFY the discovery rules take, or a confirm read: the generator
        self._state = _BY_RULES
        return self._send((name, fields))

    def step(self, result: Any) -> Action:
        """The next action, from the last one's result (None, or the bytes read)."""
        state = self._state
        if state == _BY_RULES:
            return self._send(result)
        cmd = self._cmd
        assert cmd is not None
        if state == _FIRST_WRITE:
            self._state = _FIRST_SLEEP
            return SLEEP, cmd.ready_time_s
        if state == _FIRST_SLEEP:
            self._state = _FIRST_READ
            return READ, self._read_len
        assert self.framing is not None
        try:
            values = protocol.parse_response_values(cmd, result, self.framing.response)
        except (protocol.FrameError, protocol.ProtocolError):
            values = None
        if values is None:
            # the rules go on from this answer: re-read, retry or resend. Outside the except
            # clause: run inside it, the rules would chain every later error onto this one
            # (__context__), a chain that grows without end over a faulty run
            self._state = _BY_RULES
            return self._send((self._name, self._fields, result))
        self._state = _IDLE
        self.stats.ok += 1
        made = self._maker
        assert made is not None
        return DONE, made.make(values)

    def fail(self, exc: OSError) -> Action:
        """The next action after the last one's bus error, or the error the caller gets."""
        state = self._state
        if state == _BY_RULES:
            gen = self._gen
            assert gen is not None
            try:
                action = gen.throw(exc)
            except BaseException:
                self._abandon()
                raise
            if action[0] == DONE:
                self._state = _IDLE
            return action
        self._state = _IDLE
        cmd = self._cmd
        assert cmd is not None
        raise self._os_error(exc, cmd.name, "request" if state == _FIRST_WRITE else "response") from None

    def _send(self, value: Any) -> Action:
        gen = self._gen or self._restart()
        try:
            action = gen.send(value)
        except BaseException:
            self._abandon()  # the rules ended with an error: the next exchange starts anew
            raise
        if action[0] == DONE:
            self._state = _IDLE
        return action

    def _abandon(self) -> None:
        self._gen = None
        self._state = _IDLE

    def _restart(self) -> Rules:
        gen = self._gen = self.rules()
        next(gen)
        return gen

    # -- the rules generator -----------------------------------------------------------
    def rules(self) -> Rules:
        """The link's rules as one long-lived generator of I/O actions (``start`` runs it).

        Started with ``next()``, it yields ``(DONE, None)``; sent ``(name, fields)`` it
        yields the command's I/O actions, then ``(DONE, answer)``, ready for the next
        command. ``(name, fields, raw)`` goes on from the answer ``raw`` of a first try
        ``start`` made. An error it raises (``LinkError``, a bad field's ``ValueError``, a
        bus ``OSError``) ends it. Long-lived because a generator per command and its
        StopIteration cost a fifth of a round trip."""
        result: Any = None
        while True:
            request = yield DONE, result
            first: bytes | None = request[2] if len(request) > 2 else None
            name = request[0]
            fields = yield from self._exchange(name, request[1], first)
            cmd = protocol.command(name)
            result = answer(cmd, tuple(cmd.response_layout.flatten(fields)))

    def _exchange(self, name: str, fields: dict[str, Any], first: bytes | None = None) -> Exchange:
        """One command; ``first``: the answer of the first try ``start`` made (counted,
        version known, no confirm read)."""
        if first is not None:
            cmd, read_len, frame = self._frame(name, fields)
            result = yield from self._transacted(cmd, frame, read_len, name, fields, first)
            self.stats.ok += 1
            return result
        if name == "IDENTIFY" and not fields and (self.framing is None or self.framing.version == 1):
            # the call is the discovery, or asks the same in version 1: a popcount-guarded
            # answer, taken when two agree (host.link.discovery)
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
            result = yield from self.transact(cmd, frame, read_len, self._check(), first)
        except WrongVersion as exc:
            before = self.version
            self.stats.rediscoveries += 1
            yield from self._discover(name, exc.reason + "; ")
            if self.version == before and not cmd.response_size:
                # the line is bad, not the version; a command that answers data changes
                # nothing, so only it may be sent once more (the tries may have executed)
                self.stats.count("exhausted")
                raise RetriesExhausted(self.address, cmd.name, exc.reason) from None
            cmd, read_len, frame = self._frame(name, fields)
            try:
                result = yield from self.transact(cmd, frame, read_len, self._check(), None)
            except WrongVersion as again:
                self.stats.count("exhausted")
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
            entry = self._commands[name] = (c, max(c.response_size + 3, ERROR_RESPONSE_LEN), plain,
                                            maker(c))
        cmd, read_len, plain, _ = entry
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
        """Version discovery ahead of command ``name`` (``host.link.discovery``)."""
        return (yield from discover(self, name, why))

    def transact(
        self, cmd: protocol.Command, frame: bytes, read_len: int, check: protocol.FrameCheck,
        first: bytes | None = None,
    ) -> Exchange:
        """One request, re-read and re-sent as the rules say, answers checked by ``check``;
        ``first``: the request was written and this read already (the first try of ``start``).
        Public for version discovery (``host.link.discovery``), which runs it for IDENTIFY."""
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
                    if rereads >= self.limits.max_rereads:
                        # what a module answers in the other version looks corrupted, every time
                        raise WrongVersion(self.address, cmd.name,
                                            f"{rereads + 1} corrupted responses, last: {exc}") from None
                    rereads += 1
                    stats.count("rereads")
                    continue
                except protocol.ProtocolError as exc:
                    code = int(exc.code)
                    if code == protocol.ErrorCode.BUSY:
                        if busy >= self.limits.max_busy_retries:
                            raise self._give_up(cmd, f"still BUSY after {busy + 1} reads") from None
                        busy += 1
                        stats.count("busy_retries")
                        yield SLEEP, self.limits.busy_retry_s
                        continue
                    if code in _RESEND_CODES:
                        rejected = code
                        break
                    stats.count("module_errors")
                    stats.errors_by_code[error_label(code)] += 1
                    raise ModuleError(self.address, cmd.name, code) from None
                return result
            # the module rejected the request unexecuted: it may be sent again
            all_bad_checksum = all_bad_checksum and rejected == protocol.ErrorCode.BAD_CHECKSUM
            if resends >= (self.limits.max_read_resends if cmd.response_size else self.limits.max_resends):
                if all_bad_checksum:
                    raise WrongVersion(self.address, cmd.name, f"request rejected as corrupted "
                                        f"(BAD_CHECKSUM) {resends + 1} times")
                raise self._give_up(
                    cmd, f"request rejected as corrupted ({error_label(rejected)}) {resends + 1} times"
                )
            resends += 1
            stats.count("resends")

    def _give_up(self, cmd: protocol.Command, reason: str) -> RetriesExhausted:
        self.stats.count("exhausted")
        return RetriesExhausted(self.address, cmd.name, reason)

    def _os_error(self, exc: OSError, command: str, during: str) -> OSError | LinkError:
        if exc.errno in (errno.EREMOTEIO, errno.ENXIO):
            self.stats.count("nacks")
            return NoAcknowledge(self.address, command, during)
        return exc
