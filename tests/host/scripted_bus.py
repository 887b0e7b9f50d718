"""A scripted smbus2-like bus for link tests: a module answer held until the next request,
and chosen reads replaced by corrupted bytes (as the fault injector does on the wire)."""

from __future__ import annotations

import ctypes
from collections.abc import Callable
from typing import Any

from smbus2 import i2c_msg

I2C_M_RD = 0x0001
READ_TIME_S = 0.0002  # each message moves the clock on: the driver sees time pass


class FakeClock:
    def __init__(self, t: float = 10.0) -> None:
        self.t = t

    def now(self) -> float:
        return self.t

    def sleep(self, dt_s: float) -> None:
        self.t += max(0.0, dt_s)


class ScriptedBus:
    """``respond(request frame) -> response frame`` is the module; ``corrupt`` holds, per
    coming read, a function of the held response (None: that read is clean)."""

    def __init__(self, clock: FakeClock, respond: Callable[[bytes], bytes]) -> None:
        self.clock = clock
        self.respond = respond
        self.held = b""
        self.corrupt: list[Callable[[bytes], bytes] | None] = []
        self.writes: list[bytes] = []
        self.reads: list[int] = []  # lengths read

    def i2c_rdwr(self, *msgs: i2c_msg) -> None:
        for m in msgs:
            self.clock.sleep(READ_TIME_S)
            if m.flags & I2C_M_RD:
                data = self.held
                if self.corrupt:
                    hit = self.corrupt.pop(0)
                    data = hit(data) if hit is not None else data
                out = (data + b"\xff" * m.len)[: m.len]
                self.reads.append(m.len)
                ctypes.memmove(m.buf, out, m.len)
            else:
                frame = ctypes.string_at(m.buf, m.len)
                self.writes.append(frame)
                self.held = self.respond(frame)

    def close(self) -> None:
        pass


def flips(bits: tuple[int, ...]) -> Callable[[bytes], bytes]:
    from host.link.crc_blind import flip

    return lambda data: flip(data, bits)


def fields_of(answer: dict[str, Any]) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, (list, tuple)) else v for k, v in answer.items()}
