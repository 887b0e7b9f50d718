"""What the host's links counted since the last look: their events, as they happen.

For observers of a running host (the recording's link events): ``changed()`` is
one cheap sum per module, and ``events()`` the details only when something grew.
Counters only grow, so a changed sum is a new event. ``on_count`` is told as soon
as a counter grows (``LinkStats.count``, the rules' reboot count), so an observer
looks only then, not before every bus transaction.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Final, Protocol, get_args

from host.link.stats import Event, LinkStats


class _Client(Protocol):
    @property
    def stats(self) -> LinkStats: ...


class _Rules(Protocol):
    @property
    def watchers(self) -> list[Callable[[], None]]: ...


class Watched(Protocol):
    """What the watch reads of a module driver (``host.drivers.ModuleDriver``)."""

    @property
    def client(self) -> _Client: ...

    @property
    def reboots(self) -> int: ...

    @property
    def rules(self) -> _Rules: ...

# LinkStats's event counters (docs/host.md), then the driver's reboots recovered
EVENTS: Final[tuple[str, ...]] = (*get_args(Event), "reboots")


def _counts(stats: LinkStats, drv: Watched) -> tuple[int, int, int, int, int, int, int]:
    return (stats.rereads, stats.busy_retries, stats.resends, stats.nacks, stats.module_errors,
            stats.exhausted, drv.reboots)


def _sum(stats: LinkStats, drv: Watched) -> int:
    return (stats.rereads + stats.busy_retries + stats.resends + stats.nacks
            + stats.module_errors + stats.exhausted + drv.reboots)


class LinkWatch:
    """The link events of ``drivers`` (by module name) since the last ``events()``."""

    def __init__(self, drivers: Mapping[str, Watched],
                 on_change: Callable[[int], None] | None = None,
                 on_count: Callable[[], None] | None = None) -> None:
        """``on_change(t_ns)``: what ``check(t_ns)`` calls when a counter grew;
        ``on_count()``: told each time a counter grows, until ``close()``."""
        self.on_change = on_change
        self.on_count = on_count
        self.names = list(drivers)
        # the host sets a driver's client and a client's stats once, in their constructors
        self._sources = [(drv.client.stats, drv) for drv in drivers.values()]
        self._seen = [_counts(s, d) for s, d in self._sources]
        self._sums = [_sum(s, d) for s, d in self._sources]
        self._told = ([s.watchers for s, _d in self._sources]
                      + [d.rules.watchers for _s, d in self._sources]) if on_count else []
        for watchers in self._told:
            watchers.append(self._counted)

    def _counted(self) -> None:
        if self.on_count is not None:
            self.on_count()

    def close(self) -> None:
        """``on_count`` is told no more."""
        for watchers in self._told:
            if self._counted in watchers:
                watchers.remove(self._counted)
        self._told = []

    def changed(self) -> bool:
        """Whether any counter grew since the last ``events()``."""
        for i, (stats, drv) in enumerate(self._sources):
            if _sum(stats, drv) != self._sums[i]:
                return True
        return False

    def check(self, t_ns: int) -> None:
        """``on_change(t_ns)`` if any counter grew."""
        if self.on_change is not None and self.changed():
            self.on_change(t_ns)

    def events(self) -> list[tuple[str, str, int, int]]:
        """(module, event, new count, total) of every counter that grew, in ``EVENTS`` order."""
        out: list[tuple[str, str, int, int]] = []
        for i, (stats, drv) in enumerate(self._sources):
            now = _counts(stats, drv)
            before = self._seen[i]
            if now == before:
                continue
            self._seen[i] = now
            self._sums[i] = sum(now)
            for key, total, was in zip(EVENTS, now, before, strict=True):
                if total > was:
                    out.append((self.names[i], key, total - was, total))
        return out
