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
   byte was hit), once a re-read has shown the module really holds it.

Write and read are separate ``i2c_rdwr`` calls so the host waits the ready
time itself; that works at 100 and 400 kHz alike, where a combined write+read
would get BUSY at 400 kHz (protocol-v1.md section 7).

Errors: ``NoAcknowledge`` (the address was not acknowledged: module absent,
unpowered or booting), ``ModuleError`` (an error response, with its code),
``RetriesExhausted`` (re-reads, BUSY retries or resends used up). All are
``LinkError``. ``LinkStats`` counts every retry and error.
"""

from __future__ import annotations

import errno
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, Protocol

from smbus2 import i2c_msg

import protocol
from host.clock import Clock
from host.errors import LinkError

ERROR_RESPONSE_LEN = 4  # CODE|0x80, LEN=1, error byte, CHK


class Bus(Protocol):
    """The part of ``smbus2.SMBus`` the host uses."""

    def i2c_rdwr(self, *i2c_msgs: i2c_msg) -> None: ...

    def close(self) -> None: ...


class NoAcknowledge(LinkError):
    def __init__(self, address: int, command: str, during: str) -> None:
        super().__init__(
            f"no device acknowledged address 0x{address:02X} ({command}, {during}): "
            "module absent or unpowered"
        )
        self.address = address
        self.command = command


class ModuleError(LinkError):
    def __init__(self, address: int, command: str, code: int) -> None:
        try:
            label = protocol.ErrorCode(code).name
        except ValueError:
            label = f"0x{code:02X}"
        super().__init__(f"module 0x{address:02X} answered {command} with error {label}")
        self.address = address
        self.command = command
        self.code = code


class RetriesExhausted(LinkError):
    def __init__(self, address: int, command: str, reason: str) -> None:
        super().__init__(f"module 0x{address:02X}, {command}: {reason}")
        self.address = address
        self.command = command
        self.reason = reason


@dataclass
class LinkStats:
    calls: int = 0
    ok: int = 0
    rereads: int = 0  # responses rejected by checksum/framing and read again
    busy_retries: int = 0
    resends: int = 0  # requests the module reported as corrupted, sent again
    nacks: int = 0
    module_errors: int = 0
    exhausted: int = 0
    errors_by_code: Counter[str] = field(default_factory=Counter)

    def as_dict(self) -> dict[str, Any]:
        d = {k: v for k, v in self.__dict__.items() if k != "errors_by_code"}
        d["errors_by_code"] = dict(self.errors_by_code)
        return d


_RESEND_CODES = {protocol.ErrorCode.BAD_CHECKSUM, protocol.ErrorCode.BAD_LENGTH}


class _GarbledRequest(ModuleError):
    """An error response for another CODE: the request's CODE was corrupted on the wire."""


def _foreign_error(raw: bytes, code: int) -> tuple[int, int] | None:
    """(CODE, error) if ``raw`` is a valid error frame for some other CODE, else None."""
    try:
        rcode, data = protocol.decode_frame(protocol.split_read(raw))
    except protocol.FrameError:
        return None
    if rcode & 0x80 and len(data) == 1 and rcode != (code | 0x80):
        return rcode, data[0]
    return None


class ProtocolClient:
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
    ) -> None:
        self.bus = bus
        self.address = address
        self.clock = clock
        self.max_rereads = max_rereads
        self.max_busy_retries = max_busy_retries
        self.busy_retry_s = busy_retry_s
        self.max_resends = max_resends
        self.stats = LinkStats()
        # i2c_msg objects are reused: the kernel (or the emulator's facade) only reads a write
        # message's buffer and overwrites a read message's, and every ctypes buffer made per
        # call costs time on the robot's CPU too (two per command, ~300 commands a second)
        self._read_msgs: dict[int, i2c_msg] = {}
        self._write_msgs: dict[bytes, i2c_msg] = {}
        self._commands: dict[str, tuple[protocol.Command, int]] = {}

    def _write_msg(self, frame: bytes) -> i2c_msg:
        msg = self._write_msgs.get(frame)
        if msg is None:
            if len(self._write_msgs) >= 64:  # changing speeds make new frames: stay small
                self._write_msgs.clear()
            msg = self._write_msgs[frame] = i2c_msg.write(self.address, frame)
        return msg

    def _read_msg(self, length: int) -> i2c_msg:
        msg = self._read_msgs.get(length)
        if msg is None:
            msg = self._read_msgs[length] = i2c_msg.read(self.address, length)
        return msg

    def _rdwr(self, msg: i2c_msg, command: str, during: str) -> None:
        try:
            self.bus.i2c_rdwr(msg)
        except OSError as exc:
            if exc.errno in (errno.EREMOTEIO, errno.ENXIO):
                self.stats.nacks += 1
                raise NoAcknowledge(self.address, command, during) from None
            raise

    def call(self, name: str, **fields: Any) -> dict[str, Any]:
        """Send one command and return its decoded response fields."""
        entry = self._commands.get(name)
        if entry is None:
            c = protocol.command(name)
            entry = self._commands[name] = (c, max(c.response_size + 3, ERROR_RESPONSE_LEN))
        cmd, read_len = entry
        frame = protocol.request(cmd, **fields)
        self.stats.calls += 1
        resends = 0
        while True:
            self._rdwr(self._write_msg(frame), cmd.name, "request")
            self.clock.sleep(cmd.ready_time_s)
            try:
                return self._read_response(cmd, read_len)
            except ModuleError as exc:
                garbled = isinstance(exc, _GarbledRequest)
                if (garbled or exc.code in _RESEND_CODES) and resends < self.max_resends:
                    resends += 1
                    self.stats.resends += 1
                    continue
                if garbled:
                    raise ModuleError(exc.address, exc.command, exc.code) from None
                raise

    def _read_response(self, cmd: protocol.Command, read_len: int) -> dict[str, Any]:
        rereads = busy = 0
        last_foreign: tuple[int, int] | None = None
        while True:
            msg = self._read_msg(read_len)
            self._rdwr(msg, cmd.name, "response")
            raw = bytes(msg)
            try:
                result = protocol.parse_response(cmd, raw)
            except protocol.FrameError as exc:
                foreign = _foreign_error(raw, cmd.code)
                if foreign is not None and foreign == last_foreign:
                    # the same well-formed error for another CODE, twice: the module really
                    # holds it, so our request arrived garbled (and was rejected unexecuted)
                    raise _GarbledRequest(self.address, cmd.name, foreign[1]) from None
                last_foreign = foreign
                # corrupted on the way back: the module still holds the answer
                if rereads >= self.max_rereads:
                    self.stats.exhausted += 1
                    raise RetriesExhausted(
                        self.address, cmd.name, f"{rereads + 1} corrupted responses, last: {exc}"
                    ) from None
                rereads += 1
                self.stats.rereads += 1
                continue
            except protocol.ProtocolError as exc:
                code = int(exc.code)
                if code == protocol.ErrorCode.BUSY:
                    if busy >= self.max_busy_retries:
                        self.stats.exhausted += 1
                        raise RetriesExhausted(
                            self.address, cmd.name, f"still BUSY after {busy + 1} reads"
                        ) from None
                    busy += 1
                    self.stats.busy_retries += 1
                    self.clock.sleep(self.busy_retry_s)
                    continue
                self.stats.module_errors += 1
                try:
                    self.stats.errors_by_code[protocol.ErrorCode(code).name] += 1
                except ValueError:
                    self.stats.errors_by_code[f"0x{code:02X}"] += 1
                raise ModuleError(self.address, cmd.name, code) from None
            self.stats.ok += 1
            return result
