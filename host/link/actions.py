"""The I/O actions the link's rules ask their driver for (``host.link.rules``), and the bus.

An action is ``(kind, argument)``; the driver does it and hands the rules its result:

- ``(WRITE, frame)``: write the request frame in one message; result None;
- ``(SLEEP, seconds)``: wait (a ready time, a BUSY pause); result None;
- ``(READ, n)``: read ``n`` bytes in one message; result the bytes read;
- ``(DONE, answer)``: the command's answer; the exchange is over.

A bus ``OSError`` of a WRITE or READ goes to the rules instead of a result.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any, Final, Protocol

from smbus2 import i2c_msg

# ints compare fastest in the drivers' loops
WRITE: Final = 0
READ: Final = 1
SLEEP: Final = 2
DONE: Final = 3

Action = tuple[int, Any]
Exchange = Generator[Action, Any, dict[str, Any]]
"""One part of an exchange, run with ``yield from``: it yields actions and returns the fields."""
Rules = Generator[Action, Any, None]
"""The rules' long-lived generator of every exchange (``LinkRules.rules``)."""


class Bus(Protocol):
    """The part of ``smbus2.SMBus`` the host uses."""

    def i2c_rdwr(self, *i2c_msgs: i2c_msg) -> None: ...

    def close(self) -> None: ...
