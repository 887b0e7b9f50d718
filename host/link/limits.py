"""``LinkLimits``: how often the link's rules retry, the one place their defaults are written."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass


@dataclass(frozen=True)
class LinkLimits:
    """The link's retry budgets (docs/host.md has the rules that spend them)."""

    max_rereads: int = 3  # re-reads of a response the check rejected
    max_busy_retries: int = 20  # re-reads of a BUSY answer
    busy_retry_s: float = 100e-6  # the pause before each of them
    max_resends: int = 2  # resends of a request the module rejected unexecuted
    max_read_resends: int = 5
    """The resend budget of a command that answers data (IDENTIFY, the GET_ commands): it
    changes nothing, so sending it again is always safe, and each try costs ~1 ms of a
    10 ms tick."""


DEFAULT_LIMITS = LinkLimits()


def link_limits(limits: LinkLimits | None, overrides: dict[str, float]) -> LinkLimits:
    """``limits`` (the defaults when None) with the limits named in ``overrides`` replaced,
    the way the clients take them (``ProtocolClient(..., max_rereads=20)``)."""
    base = DEFAULT_LIMITS if limits is None else limits
    if not overrides:
        return base
    names = {f.name for f in dataclasses.fields(LinkLimits)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise TypeError(f"unknown link limit {', '.join(unknown)} (the limits: {', '.join(sorted(names))})")
    return dataclasses.replace(base, **overrides)  # type: ignore[arg-type]
