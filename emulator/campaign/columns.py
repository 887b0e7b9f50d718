"""The columns of a campaign's result table, declared once: schema, row building and docs.

A run's row is flat: who (variant, seed), how it ended (outcome, reason), its times, its
errors against the truth, the host link's counters per module, counters over the
emulator's fault log, and an experiment's figures. Columns a run cannot fill (an
``error`` row, a script run's experiment figures) are null.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import pyarrow as pa

from host.link import LinkStats

OUTCOMES = ("completed", "aborted", "error", "timeout")


@dataclass(frozen=True)
class Column:
    name: str
    type: pa.DataType
    doc: str


BASE = (
    Column("variant", pa.string(), "the [[variant]]'s name"),
    Column("seed", pa.int64(), "root of every random stream of the run"),
    Column("outcome", pa.string(), "completed, aborted (the host stopped the mission), "
           "error (the run raised) or timeout (over run_timeout_s of wall clock)"),
    Column("reason", pa.string(), "null, or one line: why the run was aborted, failed or cut"),
    Column("variant_digest", pa.string(), "hash of what the variant runs (all but the seed); "
           "a resumed campaign must match it"),
    Column("sim_time_s", pa.float64(), "simulated time: a script run's robot's virtual time "
           "at its end (boot and calibration included); an experiment's, summed over its robots"),
    Column("wall_time_s", pa.float64(), "wall-clock time of the run on its worker"),
    Column("final_position_error_m", pa.float64(), "host estimate vs truth at the end"),
    Column("final_heading_error_deg", pa.float64(), "host estimate vs truth at the end"),
    Column("window_position_error_m", pa.float64(),
           "worst position error gathered in any 10 s (the thesis's goal window)"),
    Column("window_heading_error_deg", pa.float64(),
           "worst heading error gathered in any 10 s (the thesis's goal window)"),
    Column("goal_met", pa.bool_(), "both window errors within the thesis's limits"),
)


# -- host link counters: every integer counter of host.link.rules.LinkStats, per module ----------
LINK_MODULES = ("motor", "sensor")
LINK_COUNTERS = tuple(f.name for f in dataclasses.fields(LinkStats)
                      if f.type in (int, "int")) + ("reboots_recovered",)
LINK = tuple(Column(f"link_{m}_{c}", pa.int64(), f"host link to the {m} module: {c} (docs/host.md)")
             for m in LINK_MODULES for c in LINK_COUNTERS)


def link_values(link: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    return {f"link_{m}_{c}": link.get(m, {}).get(c) for m in LINK_MODULES for c in LINK_COUNTERS}


def link_totals(links: Sequence[Mapping[str, Mapping[str, Any]]]) -> dict[str, dict[str, int]]:
    """The link counters of several robots (``HostRig.link_counters()`` each) as one row's:
    each counter summed over the robots, but ``version``, the highest any of them discovered
    (every robot of a run has the same modules' builds; 0: none got that far)."""
    out: dict[str, dict[str, int]] = {}
    for m in LINK_MODULES:
        counts = [link.get(m, {}) for link in links]
        out[m] = {c: max((n.get(c, 0) for n in counts), default=0) if c == "version"
                  else sum(n.get(c, 0) for n in counts) for c in LINK_COUNTERS}
    return out


# -- fault-log counters ------------------------------------------------------------------
@dataclass(frozen=True)
class FaultCounter:
    """Column ``fault_<name>``: the fault-log records of ``kind`` for which ``match`` holds."""

    name: str
    kind: str
    doc: str
    match: Callable[[Mapping[str, Any]], bool] = lambda rec: True


FAULT_COUNTERS = (
    FaultCounter("corruptions", "corrupt", "frames corrupted on the bus (both directions)"),
    FaultCounter("corrupt_requests", "corrupt", "corrupted requests (host to module)",
                 lambda r: r.get("direction") == "request"),
    FaultCounter("corrupt_responses", "corrupt", "corrupted responses (module to host)",
                 lambda r: r.get("direction") == "response"),
    FaultCounter("undetected", "corrupt", "corrupted frames whose check still passed "
                 "(emulator/faults/oracle.py)", lambda r: bool(r.get("undetected"))),
    FaultCounter("wrong_commands", "corrupt", "corrupted requests the module executed as "
                 "another command or with other values", lambda r: bool(r.get("wrong_command"))),
    FaultCounter("wrong_data", "corrupt", "corrupted responses that passed the host's frame "
                 "check with changed data", lambda r: bool(r.get("wrong_data"))),
    FaultCounter("wrong_data_used", "corrupt", "of those, the ones the host used (its confirm "
                 "read, discovery and plausibility rules did not refuse them)",
                 lambda r: bool(r.get("wrong_data")) and not r.get("host_rejected")),
    FaultCounter("nacks", "nack", "addressings answered with a NACK by the nack fault"),
    FaultCounter("reboots", "reset_module", "module resets injected (reset_module)"),
)
FAULTS = tuple(Column(f"fault_{c.name}", pa.int64(), c.doc) for c in FAULT_COUNTERS)


def fault_values(log: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    return {f"fault_{c.name}": sum(1 for r in log if r.get("kind") == c.kind and c.match(r))
            for c in FAULT_COUNTERS}


# -- experiment figures (declared with the experiments, emulator/campaign/jobs.py) ----------
def figure_columns(figures: Mapping[str, Sequence[tuple[str, str]]]) -> tuple[Column, ...]:
    seen: dict[str, Column] = {}
    for exp, cols in figures.items():
        for name, doc in cols:
            seen.setdefault(name, Column(name, pa.float64(), f"{exp}: {doc}"))
    return tuple(seen.values())


def schema(columns: Sequence[Column]) -> pa.Schema:
    return pa.schema([pa.field(c.name, c.type) for c in columns])


def table(rows: Sequence[Mapping[str, Any]], columns: Sequence[Column]) -> pa.Table:
    """Rows as a table of exactly ``columns`` (missing values null; unknown keys refused)."""
    names = {c.name for c in columns}
    for r in rows:
        extra = set(r) - names
        if extra:
            raise KeyError(f"row has undeclared column(s) {sorted(extra)}")
    return pa.Table.from_pylist([dict(r) for r in rows], schema=schema(columns))
