"""Write docs/fidelity.md (and docs/img/drift.png): the emulator against the thesis's tables.

``python docs/gen_fidelity.py [--jobs N] [--no-600] [--quick]``

Runs, with the default scenario (emulator/sensors/params.py, emulator/scenario/):

- the drift rows of table 5.4 (hardware.md section 6) with t = 30, 60, 300 s and, unless
  ``--no-600``, the 600 s row (marked: it is not part of the acceptance band), each with
  the table's n runs; row i uses seeds ``1000 * i + k``, k = 0 .. n - 1;
- every row of the straight-line table 5.5, one run each, seed 0;
- the rotation procedure (n = 1, 4, 10 cycles of 90 deg at 50 and 200 mm/s, seeds 0-2) and
  4 independent turns with the correction factor 1.04 and 1.0 (docs/fidelity_motion.py);
- the square (UMBmark, 900 mm at 50 mm/s, 4 runs each way on one robot) with every error
  source on, then with each switched off alone: the error budget.

Independent runs go to the campaigns' engine (docs/campaigns.md): a local Dask cluster of
``--jobs`` workers (default: the CPU count, at most 4), ``--scheduler ADDRESS`` for an
existing one, or ``--engine processes`` for a process pool; the results do not depend on
the engine or the number of jobs. A progress line goes to stderr.
``--quick`` runs n = 2 for three 30 s drift rows and a few straight rows (to try the script, not
for the committed document).

``--only straight`` (or ``drift``, ``rotate``, ``square``) runs that section's experiments alone and
replaces just that section of the existing docs/fidelity.md; the other sections and the
header keep the numbers of their last full run (``--only drift``, ``rotate``, ``square`` also
rewrite their plots).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from concurrent.futures import Future, as_completed
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from fidelity_motion import (  # noqa: E402
    MOTION_FNS,
    motion_cost,
    motion_jobs,
    rotate_plot,
    rotate_section,
    square_plot,
    square_section,
)
from fidelity_straight import EXTRA_STRAIGHT, straight_section  # noqa: E402

from emulator.campaign.engine import ENGINES  # noqa: E402
from emulator.chips import l3gd20  # noqa: E402
from emulator.experiments import thesis  # noqa: E402
from emulator.experiments.procedures import drift, straight  # noqa: E402
from emulator.experiments.stats import mean_abs, miss_probability, within_band  # noqa: E402
from host.progress import Progress  # noqa: E402

TARGET = ROOT / "docs" / "fidelity.md"
PLOT = ROOT / "docs" / "img" / "drift.png"
ROTATE_PLOT = ROOT / "docs" / "img" / "rotate.png"
SQUARE_PLOT = ROOT / "docs" / "img" / "square.png"
ACCEPT_T_S = (30.0, 60.0, 300.0)
BAND = 2.0
# one-way legs that are not in table 5.5: the cross-track trend without reversals
SECTIONS = ("drift", "straight", "rotate", "square")


def _drift_job(t_s: float, beta: float, seed: int) -> dict[str, Any]:
    r = drift(t_s, beta, 1, seed=seed)
    run = r.runs[0]
    return {"dpsi_deg": run.dpsi_deg, "t_s": run.t_s, "yaw_deg": run.yaw_deg}


def _straight_job(v: float, s: float, n: int, seed: int) -> dict[str, Any]:
    r = straight(v, s, n, seed=seed)
    return {"ex_mm": r.ex_mm, "ey_mm": r.ey_mm}


def _tuple(key: Any) -> Any:
    return tuple(_tuple(k) for k in key) if isinstance(key, list) else key


def _sim_cost(kind: str, args: tuple[Any, ...]) -> float:
    """Rough virtual seconds of a job, to start the long ones first."""
    if kind == "drift":
        return float(args[0]) + 12.0
    if kind == "straight":
        v, s, n, _ = args
        return n * (s / v + 1.0)
    return motion_cost(kind, args)


def _fmt(v: float, nd: int = 2) -> str:
    return f"{v:.{nd}f}"


def _ratio_mark(ratio: float) -> str:
    return "ok" if within_band(ratio, BAND) else "**outside 2x**"


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=min(4, os.cpu_count() or 1))
    ap.add_argument("--engine", choices=sorted(ENGINES), default="dask",
                    help="the campaigns' engine the runs go to (docs/campaigns.md)")
    ap.add_argument("--scheduler", default=None, help="an existing Dask scheduler's address")
    ap.add_argument("--no-600", action="store_true", help="skip the 600 s drift row")
    ap.add_argument("--quick", action="store_true", help="n = 2 per drift row, few straight rows")
    ap.add_argument("--cache", type=Path, default=None,
                    help="JSON file of raw results: read if it exists (no runs), else written")
    ap.add_argument("--only", choices=SECTIONS, default=None,
                    help="run one section and replace only it in the existing docs/fidelity.md")
    args = ap.parse_args(argv)
    only = args.only
    if only is not None and not TARGET.exists():
        ap.error(f"--only needs an existing {TARGET.relative_to(ROOT)} to update")

    drift_rows = [(i, r) for i, r in enumerate(thesis.DRIFT_TABLE)
                  if r.t_s in ACCEPT_T_S or (r.t_s == 600 and not args.no_600)]
    if args.quick:
        drift_rows = [(i, r) for i, r in drift_rows if r.t_s <= 30][:3]
    straight_rows = list(enumerate(thesis.STRAIGHT_TABLE))
    if args.quick:
        straight_rows = [(i, r) for i, r in straight_rows if r.n == 1 or r.s_mm == 3000][:6]

    jobs: list[tuple[str, Any, tuple[Any, ...]]] = []
    if only in (None, "drift"):
        for i, r in drift_rows:
            n = 2 if args.quick else r.n
            for k in range(n):
                jobs.append(("drift", (i, k), (r.t_s, r.beta, 1000 * i + k)))
    if only in (None, "straight"):
        for j, sr in straight_rows:
            jobs.append(("straight", j, (sr.v_mm_s, sr.s_mm, sr.n, 0)))
        for e in EXTRA_STRAIGHT:
            jobs.append(("straight", e, (*e, 0)))
    if only in (None, "rotate", "square"):
        jobs += motion_jobs(only)
    jobs.sort(key=lambda j: -_sim_cost(j[0], j[2]))

    fns: dict[str, Callable[..., dict[str, Any]]] = {"drift": _drift_job, "straight": _straight_job,
                                                     **MOTION_FNS}
    results: dict[tuple[str, Any], dict[str, Any]] = {}
    t0 = time.perf_counter()
    if args.cache is not None and args.cache.exists():
        for kind, key, value in json.loads(args.cache.read_text(encoding="utf-8")):
            results[(kind, _tuple(key))] = value
        wall = float(results.pop(("meta", "wall_s"))["value"])
    else:
        prog = Progress("gen_fidelity", len(jobs), "runs")
        with ENGINES[args.engine](workers=max(1, args.jobs), scheduler=args.scheduler) as pool:
            futs: dict[Future[dict[str, Any]], tuple[str, Any, tuple[Any, ...]]] = {
                pool.submit(fns[kind], *a): (kind, key, a) for kind, key, a in jobs}
            for f in as_completed(futs):
                kind, key, a = futs[f]
                results[(kind, key)] = f.result()
                prog.update(prog.done + 1, f"last {kind} {a}")
        prog.close()
        wall = time.perf_counter() - t0
        if args.cache is not None:
            raw = [[k, key, v] for (k, key), v in results.items()] + [["meta", "wall_s", {"value": wall}]]
            args.cache.write_text(json.dumps(raw), encoding="utf-8")

    if only is None:
        lines = _document(drift_rows, straight_rows, results, args, wall)
        TARGET.write_text("\n".join(lines) + "\n", encoding="utf-8")
        _plot(drift_rows, results, args)
        rotate_plot(results, ROTATE_PLOT)
        square_plot(results, SQUARE_PLOT)
        print(f"wrote {TARGET} and its plots in {wall:.0f} s", file=sys.stderr)
        return 0
    builders: dict[str, Callable[[], list[str]]] = {
        "drift": lambda: _drift_section(drift_rows, results, args),
        "straight": lambda: straight_section(straight_rows, results),
        "rotate": lambda: rotate_section(results),
        "square": lambda: square_section(results),
    }
    section = builders[only]()
    section += ["", f"(This section regenerated alone by `python docs/gen_fidelity.py --only {only}`, "
                f"{wall:.0f} s wall time.)"]
    old = TARGET.read_text(encoding="utf-8").split("\n")
    TARGET.write_text("\n".join(_splice(old, section)), encoding="utf-8")
    if only == "drift":
        _plot(drift_rows, results, args)
    elif only == "rotate":
        rotate_plot(results, ROTATE_PLOT)
    elif only == "square":
        square_plot(results, SQUARE_PLOT)
    print(f"updated the {only} section of {TARGET} in {wall:.0f} s", file=sys.stderr)
    return 0


def _splice(doc: list[str], section: list[str]) -> list[str]:
    """``doc`` with the ``## `` section whose heading is ``section[0]`` replaced by ``section``."""
    heading = section[0]
    try:
        start = doc.index(heading)
    except ValueError:  # a new section: appended
        return [*doc[:len(doc) - (doc[-1:] == [""])], "", *section, ""]
    end = next((k for k in range(start + 1, len(doc)) if doc[k].startswith("## ")), len(doc))
    # keep the blank line that separates it from the next section
    return doc[:start] + section + ([""] if end < len(doc) else []) + doc[end:]


def _document(drift_rows: list[Any], straight_rows: list[Any], results: dict[tuple[str, Any], Any],
              args: argparse.Namespace, wall: float) -> list[str]:
    from emulator.sensors.params import L3GD20Params

    g = L3GD20Params()
    cmd = "python docs/gen_fidelity.py" + (" --quick" if args.quick else "") + (
        " --no-600" if args.no_600 else "")
    out = [
        "# Fidelity: the emulator against the thesis's measurements",
        "",
        f"Generated by `{cmd}` (default scenario; {wall:.0f} s wall time with "
        f"{args.jobs} worker processes). Do not edit by hand.",
        "Reference data: hardware.md section 6 (thesis tables 5.4 and 5.5), "
        "`emulator/experiments/thesis.py`.",
        "",
        "Gyroscope (L3GD20 unit 0) defaults in effect: "
        f"noise density {g.noise_density} dps/sqrt(Hz), bias instability (Gauss-Markov) "
        f"{g.bias_instability} dps with tau {g.bias_tau_s:g} s, z scale error {g.scale_error[2]:+.3f} "
        f"(per-chip sigma {g.scale_sigma}), rate low-pass {l3gd20.BW_HZ[0][0]:g} Hz; sources in "
        "docs/sensors.md.",
        "",
    ]
    out += _drift_section(drift_rows, results, args)
    out += [""]
    out += straight_section(straight_rows, results)
    out += [""]
    out += rotate_section(results)
    out += [""]
    out += square_section(results)
    return out


def _drift_section(drift_rows: list[Any], results: dict[tuple[str, Any], Any],
                   args: argparse.Namespace) -> list[str]:
    out = [
        "## Heading drift at rest (table 5.4)",
        "",
        "Procedure `drift(t, beta, n)`: a fresh robot per run, gyro calibration with 1000 "
        "samples, Madgwick at 100 Hz, dpsi = unwrapped yaw change after t; the value is the "
        "mean of |dpsi| over n runs. Row i of the table uses seeds 1000 i .. 1000 i + n - 1. "
        f"Acceptance: every row with t = 30, 60, 300 s within a factor {BAND:g} of the thesis.",
        "",
        "| row | t [s] | n | beta | thesis [deg] | emulator [deg] | ratio | scatter (sd of mean) | |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    all_ok = True
    outside: list[str] = []
    for i, r in drift_rows:
        vals = [results[("drift", (i, k))]["dpsi_deg"] for k in range(2 if args.quick else r.n)]
        m, sd = mean_abs(vals)
        ratio = m / r.dpsi_deg
        mark = _ratio_mark(ratio)
        if r.t_s not in ACCEPT_T_S:
            mark += " (600 s row: not in the acceptance band)"
        elif not within_band(ratio, BAND):
            all_ok = False
            outside.append(f"row {i} (t {r.t_s:g} s, beta {r.beta:g}: {ratio:.2f}x)")
        out.append(f"| {i} | {r.t_s:g} | {len(vals)} | {r.beta:g} | {_fmt(r.dpsi_deg)} | {_fmt(m)} | "
                   f"{ratio:.2f} | {_fmt(sd)} | {mark} |")
    pooled: dict[float, float] = {}
    out += ["", "Pooled over the rows of each t (beta barely matters in the emulator; thesis "
            "values weighted by their n):", "",
            "| t [s] | runs | thesis [deg] | emulator [deg] | ratio |", "|---|---|---|---|---|"]
    for t in sorted({r.t_s for _, r in drift_rows}):
        rows_t = [(i, r) for i, r in drift_rows if r.t_s == t]
        ns = [2 if args.quick else r.n for _, r in rows_t]
        th = sum(r.dpsi_deg * r.n for _, r in rows_t) / sum(r.n for _, r in rows_t)
        em = [abs(results[("drift", (i, k))]["dpsi_deg"]) for (i, _), n in zip(rows_t, ns, strict=True)
              for k in range(n)]
        m = sum(em) / len(em)
        pooled[t] = m
        out.append(f"| {t:g} | {len(em)} | {th:.2f} | {m:.2f} | {m / th:.2f} |")
    rows300 = [r for _, r in drift_rows if r.t_s == 300]
    m300 = pooled.get(300, float("nan"))
    miss300 = [miss_probability(m300, r.dpsi_deg, r.n, BAND) for r in rows300]
    out += [
        "",
        f"All t = 30/60/300 s rows within {BAND:g}x: **{'yes' if all_ok else 'no'}**"
        + (f"; outside: {', '.join(outside)}." if outside else "."),
        "",
        "Scatter: for a zero-mean Gaussian drift the mean of |dpsi| over n runs has a relative "
        "standard deviation of 0.76 / sqrt(n): 17 % for n = 20, 12 % for n = 40, 34 % for "
        f"n = 5. With the emulator's pooled mean at 300 s ({m300:.1f} deg) a single n = 5 row "
        "falls outside a factor 2 of the thesis's "
        + " / ".join(f"{r.dpsi_deg:.2f}" for r in rows300) + " deg with a probability of about "
        + " / ".join(f"{100 * q:.0f}" for q in miss300) + " % (Monte Carlo of the mean of 5 |N|). "
        "The seeds are fixed by the row index (above), not chosen.",
        "",
        "What the model does and does not reproduce:",
        "",
        "- The level and the growth with time: white rate noise gives an angle random walk "
        "and, through the finite calibration (1000 samples), a residual bias that grows the "
        "angle linearly; the Gauss-Markov bias wander adds a faster-than-linear part that "
        f"takes the 300 s rows to about {m300:.1f} deg.",
        "- Not the dependence on beta. In the emulator beta hardly matters (the accelerometer "
        "does not observe yaw, and the roll/pitch noise it injects couples into the yaw only "
        "at second order); the thesis's minimum near beta 0.2-0.5 at 30 s is of the size of "
        "the table's own scatter (the two beta = 0.5 rows at 30 s read 0.22 and 0.31), so it is "
        "not modelled. The emulator's rows differ only by their seeds.",
        "- Not the 600 s row: the thesis measured 2.31 deg after 600 s, less than its own "
        "300 s rows. Mean |dpsi| of a drifting yaw does not shrink with time in any stationary "
        "error model; with n = 5 runs the thesis's scatter is about 35 % of the mean.",
        "",
        "![yaw at rest](img/drift.png)",
    ]
    return out


def _plot(drift_rows: list[Any], results: dict[tuple[str, Any], Any], args: argparse.Namespace) -> None:
    from emulator.experiments.plots import plot_series

    longest = max(r.t_s for _, r in drift_rows)
    i, r = next((i, r) for i, r in drift_rows if r.t_s == longest)
    n = 2 if args.quick else r.n
    series = []
    for k in range(n):
        d = results[("drift", (i, k))]
        series.append((f"seed {1000 * i + k} (beta {r.beta:g})", d["t_s"], d["yaw_deg"]))
    PLOT.parent.mkdir(parents=True, exist_ok=True)
    plot_series(series, PLOT, f"Yaw of the Madgwick filter at rest, default scenario ({longest:g} s)",
                "t [s]", "yaw change [deg]")


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
