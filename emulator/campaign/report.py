"""``robot-emu campaign report``: per variant the outcomes and the spread of errors and counters."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.compute as pc

from emulator.campaign.columns import BASE, FAULTS, LINK, OUTCOMES

# what the report shows of each metric
STATS = ("median", "p90", "max")
_NOT_METRICS = {"seed"}
# the errors every campaign is judged by, plotted after the spec's own columns
_ERRORS = ("final_position_error_m", "final_heading_error_deg", "window_position_error_m",
           "window_heading_error_deg")
_FAULT_COLUMNS = tuple(c.name for c in FAULTS)
_NOT_FIGURES = frozenset(c.name for c in BASE + LINK + FAULTS)
MAX_PANELS = 11  # metric panels by default: with the outcomes, a 4 x 3 grid that still reads


@dataclass
class VariantSummary:
    name: str
    runs: int
    outcomes: Counter[str]
    metrics: dict[str, dict[str, float]] = field(default_factory=dict)
    values: dict[str, list[float]] = field(default_factory=dict)


def metric_columns(t: pa.Table) -> list[str]:
    """Numeric columns with something to say: not all null, and counters not all zero."""
    out = []
    for f in t.schema:
        if f.name in _NOT_METRICS or not (pa.types.is_floating(f.type) or pa.types.is_integer(f.type)):
            continue
        col = t.column(f.name)
        if col.null_count == len(col):
            continue
        if pa.types.is_integer(f.type) and not pc.any(pc.not_equal(col, 0)).as_py():
            continue
        out.append(f.name)
    return out


def summarize(t: pa.Table) -> list[VariantSummary]:
    names = list(dict.fromkeys(t.column("variant").to_pylist()))
    metrics = metric_columns(t)
    out = []
    for name in names:
        sub = t.filter(pc.equal(t.column("variant"), name))
        s = VariantSummary(name, len(sub), Counter(sub.column("outcome").to_pylist()))
        for m in metrics:
            col = pc.cast(sub.column(m), pa.float64())
            vals = [v for v in col.to_pylist() if v is not None]
            if not vals:
                continue
            q = pc.quantile(col, q=[0.5, 0.9], interpolation="linear").to_pylist()
            s.metrics[m] = {"median": q[0], "p90": q[1], "max": max(vals)}
            s.values[m] = vals
        out.append(s)
    return out


def _num(v: float) -> str:
    if v == 0:
        return "0"
    if abs(v) >= 1000 or float(v).is_integer():
        return f"{v:.0f}"
    return f"{v:.4g}"


def report_text(source: str, t: pa.Table, summaries: list[VariantSummary]) -> str:
    lines = [f"campaign report: {source}, {len(t)} runs, {len(summaries)} variants"]
    width = max([len(m) for s in summaries for m in s.metrics] + [10])
    for s in summaries:
        counts = ", ".join(f"{s.outcomes[o]} {o}" for o in OUTCOMES if s.outcomes[o])
        lines += ["", f"variant {s.name!r}: {s.runs} runs: {counts}"]
        if s.metrics:
            lines.append("  " + " " * width + "".join(f"{h:>12}" for h in STATS))
        for m, st in s.metrics.items():
            lines.append(f"  {m:<{width}}" + "".join(f"{_num(st[h]):>12}" for h in STATS))
        failed = _failures(t, s.name)
        for seed, outcome, reason in failed[:3]:
            lines.append(f"  seed {seed} {outcome}: {reason}")
        if len(failed) > 3:
            lines.append(f"  ... and {len(failed) - 3} more runs that did not complete")
    return "\n".join(lines)


def _failures(t: pa.Table, name: str) -> list[tuple[int, str, str]]:
    sub = t.filter(pc.and_(pc.equal(t.column("variant"), name),
                           pc.not_equal(t.column("outcome"), "completed")))
    return [(r["seed"], r["outcome"], r["reason"]) for r in
            sub.select(["seed", "outcome", "reason"]).to_pylist()]


def report_dict(source: str, t: pa.Table, summaries: list[VariantSummary]) -> dict[str, Any]:
    return {"results": source, "runs": len(t),
            "variants": [{"name": s.name, "runs": s.runs, "outcomes": dict(s.outcomes),
                          "metrics": s.metrics} for s in summaries]}


class UnknownMetric(ValueError):
    """A ``--metric`` the results have no values of; the message lists those they have."""


def plot_metrics(summaries: list[VariantSummary], chosen: list[str] | None = None,
                 max_panels: int = MAX_PANELS) -> tuple[list[str], list[str]]:
    """The metrics to plot, and those left out. ``chosen``: exactly these, in this order.
    By default the ones that vary across the runs (a constant draws a flat box that says
    nothing): the spec's own first (its experiment's figures, the fault counters), then the
    errors, the other counters, the times; at most ``max_panels``."""
    present = list(dict.fromkeys(m for s in summaries for m in s.metrics))
    if chosen:
        unknown = [m for m in chosen if m not in present]
        if unknown:
            raise UnknownMetric(f"no values of {', '.join(unknown)} in these results; "
                                f"metrics with values: {', '.join(present)}")
        return list(dict.fromkeys(chosen)), [m for m in present if m not in chosen]
    varying = [m for m in present if len({v for s in summaries for v in s.values.get(m, [])}) > 1]

    def rank(m: str) -> int:
        if m not in _NOT_FIGURES:
            return 0  # a figure of the spec's experiment
        if m in _FAULT_COLUMNS:
            return 1
        if m in _ERRORS:
            return 2
        return 4 if m.endswith("_time_s") else 3

    ordered = sorted(varying, key=rank)  # stable: the table's own order within a rank
    shown = ordered[:max_panels]
    return shown, [m for m in present if m not in shown]


def plot_report(summaries: list[VariantSummary], path: Path, title: str,
                metrics: list[str]) -> None:
    """Outcome counts per variant, then one box plot per metric (a box per variant)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = 1 + len(metrics)
    cols = min(4, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 3.7 * rows), squeeze=False,
                             layout="constrained")
    flat = list(axes.flat)
    labels = [s.name for s in summaries]
    ax = flat[0]
    bottom = [0] * len(summaries)
    for o in OUTCOMES:
        counts = [s.outcomes[o] for s in summaries]
        if any(counts):
            ax.bar(labels, counts, bottom=bottom, label=o)
            bottom = [b + c for b, c in zip(bottom, counts, strict=True)]
    ax.set_title("outcomes")
    ax.set_ylabel("runs")
    ax.legend(fontsize=8)
    for ax, m in zip(flat[1:], metrics, strict=False):
        data = [s.values.get(m, []) for s in summaries]
        ax.boxplot([d if d else [float("nan")] for d in data])
        ax.set_xticks(range(1, len(labels) + 1), labels)
        ax.set_title(m, fontsize=10)
        flat_vals = [v for d in data for v in d]
        if flat_vals and min(flat_vals) > 0 and max(flat_vals) / min(flat_vals) > 1000:
            ax.set_yscale("log")  # variants decades apart (a fault mix that wrecks the estimate)
    for ax in flat:
        ax.tick_params(axis="x", labelrotation=30, labelsize=8)
    for ax in flat[n:]:
        ax.set_visible(False)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
