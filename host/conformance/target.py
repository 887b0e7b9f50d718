"""One module under test, reached through any smbus2-like bus and a clock.

Raw operations (write a frame, read n bytes, probe the address) and the few
composite ones every check uses: a request with its response after the ready
time, a snapshot of what a rejected frame must not change. Failures are
raised as ``CheckFailed`` with what was seen and what the spec expects.
"""

from __future__ import annotations

import errno
from dataclasses import dataclass, field
from typing import Any, Protocol

from smbus2 import i2c_msg

import protocol
from host.clock import Clock
from host.conformance import frames
from host.conformance.frames import Read, a_response, hexs
from protocol import Command, ErrorCode, Module

NACK_ERRNOS = (errno.EREMOTEIO, errno.ENXIO, errno.EIO)
BOOT_WAIT_MAX_S = 2.0  # longest a module may take to acknowledge after power-on or reset
POLL_S = 0.5e-3  # between polls of the address while a module boots
BUSY_POLL_S = 0.1e-3  # between re-reads of a BUSY response
BUSY_BUDGET_S = 0.5  # a response still BUSY this long after its request is a failure


class Bus(Protocol):
    def i2c_rdwr(self, *msgs: i2c_msg) -> None: ...

    def write_quick(self, i2c_addr: int, force: bool | None = None) -> None: ...


class CheckFailed(Exception):
    def __init__(self, seen: str, expected: str) -> None:
        super().__init__(f"seen {seen}; expected {expected}")
        self.seen = seen
        self.expected = expected


class CheckSkipped(Exception):
    pass


class NotAcknowledged(CheckFailed):
    def __init__(self, address: int, during: str) -> None:
        super().__init__(f"address 0x{address:02X} not acknowledged ({during})",
                         "the module acknowledges its address")


def expect(ok: bool, seen: str, expected: str) -> None:
    if not ok:
        raise CheckFailed(seen, expected)


@dataclass
class Options:
    tolerance_s: float = 0.0  # timing slack for ready times, boot, reset, watchdog
    allow_motion: bool = False


@dataclass
class Target:
    """A protocol module (motor controller or sensor module) at ``address``."""

    bus: Bus
    clock: Clock
    module: Module | None  # None: the AS1540
    address: int
    options: Options = field(default_factory=Options)
    version: int = 1  # the frame version the module speaks (found by discovery)
    last_nack_at: float = float("-inf")  # clock time of the last probe wait_ack saw NACKed

    @property
    def name(self) -> str:
        return self.module.value if self.module is not None else "adc"

    @property
    def commands(self) -> dict[int, Command]:
        assert self.module is not None
        return protocol.commands_of(self.module)

    # -- raw bus operations -------------------------------------------------------
    def write(self, data: bytes, during: str = "request") -> None:
        self._rdwr(i2c_msg.write(self.address, bytes(data)), during)

    def read(self, length: int, during: str = "response") -> bytes:
        msg = i2c_msg.read(self.address, length)
        self._rdwr(msg, during)
        return bytes(msg)

    def write_read(self, data: bytes, length: int) -> bytes:
        """Write and read back to back in one I2C_RDWR call."""
        w = i2c_msg.write(self.address, bytes(data))
        r = i2c_msg.read(self.address, length)
        self._rdwr_many((w, r), "request + response")
        return bytes(r)

    def probe(self) -> bool:
        """A zero-length write: True when the address is acknowledged."""
        try:
            self.bus.write_quick(self.address)
        except OSError as exc:
            if exc.errno in NACK_ERRNOS:
                return False
            raise
        return True

    def _rdwr(self, msg: i2c_msg, during: str) -> None:
        self._rdwr_many((msg,), during)

    def _rdwr_many(self, msgs: tuple[i2c_msg, ...], during: str) -> None:
        try:
            self.bus.i2c_rdwr(*msgs)
        except OSError as exc:
            if exc.errno in NACK_ERRNOS:
                raise NotAcknowledged(self.address, during) from None
            raise

    def wait_ack(self, max_s: float = BOOT_WAIT_MAX_S) -> float:
        """Poll until the address is acknowledged; the time it took."""
        t0 = self.clock.now()
        self.last_nack_at = float("-inf")
        while True:
            at = self.clock.now()
            if self.probe():
                break
            self.last_nack_at = at  # the module surely was not up yet when this probe began
            if self.clock.now() - t0 > max_s:
                raise CheckFailed(f"no acknowledge within {max_s:g} s",
                                  "the module acknowledges its address once booted")
            self.clock.sleep(POLL_S)
        return self.clock.now() - t0

    # -- frames ---------------------------------------------------------------------
    def frame(self, code: int, data: bytes = b"") -> bytes:
        return frames.encode(self.version, self.address, code, data)

    def request(self, cmd: Command | str, **values: Any) -> bytes:
        """The request frame of ``cmd`` in this module's version (ranges not checked)."""
        c = cmd if isinstance(cmd, Command) else protocol.command(cmd)
        return self.frame(c.code, c.request_layout.pack(values))

    def parse(self, raw: bytes) -> Read:
        return frames.parse(self.version, self.address, raw)

    def answer(self, frame: bytes, read_len: int, ready_s: float, *, strict: bool = False) -> Read:
        """Write ``frame``, wait ``ready_s`` plus the tolerance, read ``read_len`` bytes.

        A BUSY answer is read again, as a host would, until ``BUSY_BUDGET_S`` has passed (the
        ready.* checks time it; the others are about content); ``strict`` returns the first read.
        """
        self.write(frame)
        t0 = self.clock.now()
        self.clock.sleep(ready_s + self.options.tolerance_s)
        return self.read_answer(read_len, t0, strict=strict)

    def read_answer(self, read_len: int, since: float, *, strict: bool = False) -> Read:
        while True:
            got = self.parse(self.read(read_len))
            if strict or got.error != ErrorCode.BUSY:
                return got
            if self.clock.now() - since > BUSY_BUDGET_S:
                raise CheckFailed(f"still BUSY {BUSY_BUDGET_S:g} s after the request",
                                  "an answer (BUSY only until the ready time)")
            self.clock.sleep(BUSY_POLL_S)

    def call(self, name: str, **values: Any) -> dict[str, Any]:
        """One command that must succeed: its decoded response fields."""
        cmd = protocol.command(name)
        got = self.answer(self.request(cmd, **values), cmd.response_frame_size + 1,
                          cmd.ready_time_s)
        expect(got.ok and got.code == cmd.code and len(got.data) == cmd.response_size,
               f"{name} answered {got.text()}",
               f"{a_response(name)} with {cmd.response_size} data bytes")
        return cmd.response_layout.unpack(got.data) if cmd.response_size else {}

    # -- state a rejected frame must not change -----------------------------------------
    def snapshot(self) -> dict[str, Any]:
        """Module state readable from the bus, with GET_ERRORS and GET_STATUS read last."""
        snap: dict[str, Any] = {}
        if self.module is Module.MOTOR:
            for wheel in range(4):
                snap[f"GET_PID[{wheel}]"] = self.call("GET_PID", wheel=wheel)
            drive = self.call("GET_DRIVE")
            snap["GET_DRIVE"] = {"mode": drive["mode"], "duties_permille": drive["duties_permille"]}
        elif self.module is Module.SENSOR:
            snap["GET_IMU_CONFIG"] = self.call("GET_IMU_CONFIG")
        snap["GET_ERRORS"] = self.call("GET_ERRORS")
        snap["GET_STATUS"] = self.call("GET_STATUS")
        return snap

    SNAPSHOT_REQUESTS = {Module.MOTOR: 7, Module.SENSOR: 3}

    def expect_rejected(self, frame: bytes, code: int, error: ErrorCode, what: str) -> None:
        """``frame`` is answered by exactly the error response and changes only the counters."""
        before = self.snapshot()
        raw = self.answer(frame, 8, protocol.DEFAULT_READY_TIME_S).raw
        want = frames.error_frame(self.version, self.address, code, error)
        expect(raw[: len(want)] == want,
               f"{what} ({hexs(frame)}) answered {self.parse(raw).text()}",
               f"{error.name}: {hexs(want)}")
        after = self.snapshot()
        self._expect_only_counters_moved(before, after, error, what)

    def _expect_only_counters_moved(self, before: dict[str, Any], after: dict[str, Any],
                                    error: ErrorCode, what: str) -> None:
        assert self.module is not None
        for key in before:
            if key in ("GET_STATUS", "GET_ERRORS"):
                continue
            expect(after[key] == before[key], f"after {what}: {key} {before[key]} -> {after[key]}",
                   "a rejected request changes no state")
        sb, sa = before["GET_STATUS"], after["GET_STATUS"]
        n = self.SNAPSHOT_REQUESTS[self.module]
        want_frames = (sb["rx_frames"] + n) & 0xFFFF
        expect(sa["rx_frames"] == want_frames,
               f"after {what}: rx_frames {sb['rx_frames']} -> {sa['rx_frames']} "
               f"({n} accepted requests in between)",
               f"rx_frames {want_frames} (a rejected request is not counted)")
        want_errors = (sb["rx_errors"] + 1) & 0xFFFF
        expect(sa["rx_errors"] == want_errors,
               f"after {what}: rx_errors {sb['rx_errors']} -> {sa['rx_errors']}",
               f"rx_errors {want_errors}")
        eb, ea = before["GET_ERRORS"], after["GET_ERRORS"]
        counter = error.name.lower()
        for name, value in eb.items():
            step = 1 if name == counter and value < 0xFFFF else 0
            expect(ea[name] == value + step,
                   f"after {what}: GET_ERRORS.{name} {value} -> {ea[name]}",
                   f"GET_ERRORS.{name} {value + step}")
