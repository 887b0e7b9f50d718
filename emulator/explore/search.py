"""The search: Hypothesis draws schedules from ``emulator.strategies``, stops at the first
that breaks the property and shrinks it, all within the budget of runs.

Reproducible by construction: Hypothesis is seeded with ``--seed`` (``hypothesis.seed``),
has no example database, runs only its generate and shrink phases, and sees the same
answer for the same schedule every time (each is run once; ``Runs``). What else its
engine depends on (a wall-clock limit on shrinking, constants from the modules imported
so far) is fixed while the search runs (``_reproducible``): ``--budget`` bounds the
shrink, so a slow machine finds what a fast one finds.

The budget counts distinct schedules run, the fault-free baseline first (it gives the
time span faults are drawn in). Once it is spent while generating, the search ends; while
shrinking, a schedule not yet run counts as not failing, so Hypothesis ends with the
smallest failing schedule it has seen.

Parallel runs need the generation order before the answers: a first, dry pass of the
same seeded Hypothesis search in which every schedule passes gives it (the real pass
asks for the same schedules until one fails), and ``Runs`` runs them ahead on the engine.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from hypothesis import HealthCheck, Phase, Verbosity, given, seed, settings

from emulator.explore.prop import Property, PropertyError, Verdict
from emulator.explore.runs import Key, Runs, schedule_key
from emulator.strategies import Fault, fault_schedules

FAILED_RUN = ("error", "timeout")  # a run that raised or hung breaks any property


@dataclass
class SearchConfig:
    budget: int
    seed: int
    kinds: list[str] | None = None
    max_faults: int = 3


@dataclass
class Progress:
    """Where the search is, for the progress line."""

    budget: int
    tried: int = 0
    found_at: int | None = None  # the count of tried when the first violation ran
    shrink_runs: int = 0
    shrink_steps: int = 0  # smaller failing schedules found while shrinking

    @property
    def shrinking(self) -> bool:
        return self.found_at is not None


@dataclass
class SearchResult:
    progress: Progress
    span_s: tuple[float, float]
    baseline: dict[str, Any]
    minimal: list[Fault] | None = None  # None: no violation within the budget
    minimal_result: dict[str, Any] | None = None
    verdict: Verdict | None = None
    first_failing: list[Fault] | None = None
    budget_spent: bool = False
    notes: list[str] = field(default_factory=list)


class _Spent(BaseException):
    """The budget ran out while generating: the search is over (a BaseException, so that
    Hypothesis does not take it for a failure to shrink)."""


class _Abort(BaseException):
    """A property that cannot be evaluated: out of Hypothesis at once, not shrunk."""

    def __init__(self, error: PropertyError) -> None:
        self.error = error


class _Violation(Exception):
    """The property does not hold (Hypothesis's failure, which it shrinks)."""


def verdict_of(prop: Property, result: dict[str, Any]) -> Verdict:
    if result.get("outcome") in FAILED_RUN:
        return Verdict(False, None, {"outcome": result["outcome"], "reason": result.get("reason")})
    return prop.check(result)


def search(prop: Property, runs: Runs, config: SearchConfig,
           on_progress: Callable[[Progress], None] = lambda p: None) -> SearchResult:
    """Search within ``config.budget`` runs; PropertyError when the property cannot be
    evaluated on a result (an unknown name is found on the baseline's)."""
    progress = Progress(config.budget)
    baseline = runs.result([])
    progress.tried = 1
    on_progress(progress)
    verdict = verdict_of(prop, baseline)
    span = (0.0, math.floor(float(baseline.get("sim_time_s") or 0.0) * 10) / 10)
    out = SearchResult(progress, span, baseline)
    if not verdict.holds:
        progress.found_at = 1
        out.minimal, out.minimal_result, out.verdict, out.first_failing = [], baseline, verdict, []
        out.notes.append("the property does not hold without any fault")
        return out
    if span[1] <= 0.0:
        raise PropertyError("the fault-free run took no time: nothing to place faults in")
    strategy = fault_schedules(kinds=config.kinds, max_faults=config.max_faults, span_s=span)
    seen: set[Key] = {schedule_key([])}
    failing: dict[Key, tuple[list[Fault], dict[str, Any], Verdict]] = {}
    last: list[Key] = []

    def ask(schedule: list[Fault]) -> None:
        key = schedule_key(schedule)
        if key not in seen:
            if progress.tried >= config.budget:
                if progress.found_at is None:
                    raise _Spent
                return  # shrinking past the budget: not run, so not failing
            seen.add(key)
            progress.tried += 1
            if progress.shrinking:
                progress.shrink_runs += 1
            result = runs.result(schedule)
            try:
                v = verdict_of(prop, result)
            except PropertyError as e:
                raise _Abort(e) from None
            if not v.holds:
                if progress.found_at is None:
                    progress.found_at = progress.tried
                    out.first_failing = schedule
                    runs.stop_ahead()
                else:
                    progress.shrink_steps += 1
                failing[key] = (schedule, result, v)
            on_progress(progress)
        if key in failing:
            last[:] = [key]
            raise _Violation

    if runs.executor is not None:
        runs.plan(_generation_order(strategy, config, seen))
    try:
        with _reproducible():
            _hypothesis(strategy, config)(ask)()
    except _Spent:
        out.budget_spent = True
    except _Abort as a:
        raise a.error from None
    except _Violation:
        pass
    finally:
        runs.stop_ahead()
    if last:  # Hypothesis's final replay is of the smallest failing schedule
        out.minimal, out.minimal_result, out.verdict = failing[last[0]]
    return out


def _hypothesis(strategy: Any, config: SearchConfig) -> Callable[[Callable[[list[Fault]], None]],
                                                                Callable[[], None]]:
    """The test decorator: seeded, no database, generate and shrink only, quiet."""
    s = settings(max_examples=max(10 * config.budget, 100), database=None, derandomize=False,
                 deadline=None, phases=(Phase.generate, Phase.shrink),
                 suppress_health_check=list(HealthCheck), report_multiple_bugs=False,
                 verbosity=Verbosity.quiet, print_blob=False)

    def decorate(fn: Callable[[list[Fault]], None]) -> Callable[[], None]:
        return seed(config.seed)(s(given(strategy)(fn)))

    return decorate


def _generation_order(strategy: Any, config: SearchConfig, seen: set[Key]) -> list[list[Fault]]:
    """The schedules the search will ask for while none fails: the same seeded Hypothesis
    search, dry (every schedule passes), up to the budget."""
    order: list[list[Fault]] = []
    keys = set(seen)

    def dry(schedule: list[Fault]) -> None:
        key = schedule_key(schedule)
        if key in keys:
            return
        if len(keys) >= config.budget:
            raise _Spent
        keys.add(key)
        order.append(schedule)

    with contextlib.suppress(_Spent), _reproducible():
        _hypothesis(strategy, config)(dry)()
    return order


@contextlib.contextmanager
def _reproducible() -> Iterator[None]:
    """Two things of Hypothesis's engine that depend on more than the seed, fixed while
    the search runs (neither has a setting):

    - it stops shrinking after five minutes of wall clock (MAX_SHRINKING_SECONDS): a
      slow machine would find another schedule. The budget bounds the shrink instead.
    - it mixes into its draws constants read from the "local" modules imported so far
      (``providers._get_local_constants``; an editable install is local): the same seed
      would draw other schedules in a process that has imported other modules. The
      search draws without them (Hypothesis's built-in constants stay)."""
    from hypothesis.internal.conjecture import engine, providers

    patches: list[tuple[Any, str, Any]] = []
    if hasattr(engine, "MAX_SHRINKING_SECONDS"):
        patches.append((engine, "MAX_SHRINKING_SECONDS", 10**9))
    if hasattr(providers, "_get_local_constants") and hasattr(providers, "Constants"):
        none = providers.Constants()
        patches.append((providers, "_get_local_constants", lambda: none))
    cache = getattr(getattr(providers, "CONSTANTS_CACHE", None), "cache", None)
    old = [(obj, name, getattr(obj, name)) for obj, name, _ in patches]
    for obj, name, value in patches:
        setattr(obj, name, value)
    if cache is not None:  # what it chose from the constants it had read so far
        cache.clear()
    try:
        yield
    finally:
        for obj, name, value in old:
            setattr(obj, name, value)
        if cache is not None:
            cache.clear()
