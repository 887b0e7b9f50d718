"""``LinkStats``: what the link's rules counted for one module (docs/host.md)."""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any, Literal

# the counters a watcher of the link is told of as they grow (host.link.watch.EVENTS: these,
# then the rules' reboots)
Event = Literal["rereads", "busy_retries", "resends", "nacks", "module_errors", "exhausted"]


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
    confirm_reads: int = 0  # prefix re-reads of v2 answers the CRC cannot fully guard (confirm)
    unconfirmed: int = 0  # answers that passed the check but a confirm read or a second
    # discovery answer contradicted: rejected and read again (note_rejected)
    errors_by_code: Counter[str] = field(default_factory=Counter)  # of module_errors
    # told (no argument) each time ``count`` counts an event: a recording, which then logs
    # the link's events at the next bus transaction instead of looking before every one
    watchers: list[Callable[[], None]] = field(default_factory=list, repr=False, compare=False)

    def count(self, event: Event) -> None:
        """One more ``event``; the watchers are told."""
        setattr(self, event, getattr(self, event) + 1)
        for fn in self.watchers:
            fn()

    def as_dict(self) -> dict[str, Any]:
        d = {f.name: getattr(self, f.name) for f in fields(self)
             if f.name not in ("errors_by_code", "watchers")}
        d["errors_by_code"] = dict(self.errors_by_code)
        return d
