"""``LinkDriver``: what the blocking and the asyncio client of the link have in common.

Each holds the module's ``LinkRules`` (``self.rules``) and the bus, and does the I/O the
rules ask for (``host.link.blocking``, ``host.link.aio``); nothing of the rules is here.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from mypy_extensions import mypyc_attr

from host.link.actions import Bus
from host.link.limits import LinkLimits
from host.link.messages import MessageCache
from host.link.rules import LinkRules
from host.link.stats import LinkStats


@mypyc_attr(allow_interpreted_subclasses=True)  # the asyncio client is interpreted
class LinkDriver:
    """The rules of one module address over a bus, and the names both clients answer to."""

    def __init__(self, bus: Bus, address: int, limits: LinkLimits, version: int | None) -> None:
        """``version`` None: discover it (protocol-v2.md section 2); 1 or 2: the module's, known."""
        self.bus = bus
        self.rules = LinkRules(address, limits, version)
        self.address = address
        self.limits = limits
        self.stats: LinkStats = self.rules.stats
        self.on_rejected: list[Callable[[str, dict[str, Any], bool], None]] = self.rules.on_rejected
        """Told of every answer that passed the link's check and was then rejected (by the
        link's confirm read or discovery, or by a driver's plausibility rule)."""
        self._msgs = MessageCache(address)

    @property
    def version(self) -> int | None:
        """The protocol version the module speaks; None until discovery."""
        return self.rules.version

    def note_rejected(self, command: str, fields: dict[str, Any], gave_up: bool = False) -> None:
        """Report an answer a host check refused to the ``on_rejected`` listeners."""
        self.rules.note_rejected(command, fields, gave_up)
