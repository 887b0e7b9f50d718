"""Plots of runs and experiments (matplotlib, Agg: no display needed)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from emulator.experiments.metrics import Sample


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save_plane(fig: Any, ax: Any, path: str | Path, title: str, xlabel: str, ylabel: str) -> Path:
    """Finish a plot in the plane (equal axes, grid, legend below the axes) and write it."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    _legend_below(ax)
    return _save(fig, path)


def _legend_below(ax: Any) -> None:
    # below the axes, not on them: on the axes a legend hides the paths it names
    n = len(ax.get_legend_handles_labels()[0])
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.1), frameon=False,
              ncol=min(3, max(n, 1)))


def _save(fig: Any, path: str | Path) -> Path:
    out = Path(path)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    _pyplot().close(fig)
    return out


def plot_trajectories(
    runs: Sequence[tuple[str, Sequence[Sample]]], path: str | Path, title: str,
    groups: Sequence[str] | None = None,
) -> Path:
    """Truth (solid) and host estimate (dashed) of each run, in the world frame, in mm.

    ``groups`` (one name per run, e.g. its direction) colours the runs by group, with one
    legend entry per group and line kind, so that 50 runs do not make 100 entries."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 7))
    names = list(groups) if groups is not None else [label for label, _ in runs]
    order = list(dict.fromkeys(names))
    counts = {g: names.count(g) for g in order}
    named: set[str] = set()
    for (_, samples), group in zip(runs, names, strict=True):
        color = f"C{order.index(group) % 10}"
        first = group not in named
        named.add(group)
        runs_note = f" ({counts[group]} runs)" if groups is not None else ""
        ax.plot([s.true_x_m * 1000 for s in samples], [s.true_y_m * 1000 for s in samples],
                color=color, lw=1.4, alpha=0.8,
                label=f"{group} truth{runs_note}" if first else None)
        ax.plot([s.est_x_m * 1000 for s in samples], [s.est_y_m * 1000 for s in samples],
                color=color, lw=0.9, ls="--", alpha=0.8,
                label=f"{group} host estimate" if first else None)
    if runs and runs[0][1]:
        s0 = runs[0][1][0]
        ax.plot([s0.true_x_m * 1000], [s0.true_y_m * 1000], "ko", ms=5, label="start")
    return _save_plane(fig, ax, path, title, "x [mm]", "y [mm]")


def plot_straight(result: Any, path: str | Path, title: str,
                  thesis: tuple[float, float] | None = None) -> Path:
    """The legs in the start frame, the cross-track axis stretched: the errors that matter
    are millimetres over a leg of hundreds, which axes to scale would draw as one line."""
    import math

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    s0 = result.samples[0]
    c, s = math.cos(s0.true_heading_rad), math.sin(s0.true_heading_rad)

    def start_frame(xs: list[float], ys: list[float]) -> tuple[list[float], list[float]]:
        dx = [(x - s0.true_x_m) * 1000 for x in xs]
        dy = [(y - s0.true_y_m) * 1000 for y in ys]
        return ([c * a + s * b for a, b in zip(dx, dy, strict=True)],
                [-s * a + c * b for a, b in zip(dx, dy, strict=True)])

    samples = result.samples
    along, across = start_frame([p.true_x_m for p in samples], [p.true_y_m for p in samples])
    ax.plot(along, across, color="C0", lw=1.6, label="truth (centre)")
    along, across = start_frame([p.est_x_m for p in samples], [p.est_y_m for p in samples])
    ax.plot(along, across, color="C1", lw=1.0, ls="--", label="host estimate (centre)")
    end_mm = result.s_mm if result.n % 2 else 0.0
    ax.axhline(0.0, color="k", lw=0.6, alpha=0.5)
    ax.plot([0.0], [0.0], "ko", ms=5, label="start")
    ax.plot([end_mm], [0.0], "kx", ms=9, mew=2, label=f"commanded end ({end_mm:g} mm)")
    ref = f"; thesis {thesis[0]:g}, {thesis[1]:g} mm" if thesis is not None else ""
    ax.text(0.01, 0.97, f"rear marker, final minus commanded: ex {result.ex_mm:+.2f} mm, "
            f"ey {result.ey_mm:+.2f} mm{ref}", transform=ax.transAxes, va="top", fontsize=9,
            bbox={"boxstyle": "round", "fc": "white", "alpha": 0.8})
    ax.margins(y=0.35)
    ax.set_xlabel("along the first leg [mm]")
    ax.set_ylabel("across [mm] (stretched)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    _legend_below(ax)
    return _save(fig, path)


def plot_series(
    series: Sequence[tuple[str, Sequence[float], Sequence[float]]],
    path: str | Path, title: str, xlabel: str, ylabel: str,
) -> Path:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for label, xs, ys in series:
        ax.plot(xs, ys, lw=1.0, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    if len(series) <= 12:
        ax.legend(fontsize=7, loc="best")
    return _save(fig, path)


def plot_rotation(result: Any, path: str | Path) -> Path:
    """The centre's wander during the rotation runs, in the start frame (x forward, y left):
    its path, and its position at the target orientation after each cycle (numbered)."""
    import math

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 6))
    for i, run in enumerate(result.runs):
        color = f"C{i % 10}"
        x0, y0, h0 = run.start_pose
        c, s = math.cos(h0), math.sin(h0)
        xs = [(c * (p.true_x_m - x0) + s * (p.true_y_m - y0)) * 1000 for p in run.samples]
        ys = [(-s * (p.true_x_m - x0) + c * (p.true_y_m - y0)) * 1000 for p in run.samples]
        ax.plot(xs, ys, color=color, lw=0.8, alpha=0.6)
        ax.plot([0.0] + [p.dx_mm for p in run.cycles], [0.0] + [p.dy_mm for p in run.cycles],
                "o-", color=color, ms=3, lw=1.2,
                label=f"seed {run.seed}: e_theta {run.final_error_deg:+.1f} deg")
        if len(result.runs) <= 3:
            for p in run.cycles:
                ax.annotate(str(p.cycle), (p.dx_mm, p.dy_mm), fontsize=7, color=color,
                            xytext=(3, 3), textcoords="offset points")
    ax.plot([0.0], [0.0], "k+", ms=12, label="start")
    what = "turns" if result.mode == "turns" else "cycles"
    return _save_plane(fig, ax, path, f"Centre of the robot over {result.n} {what} of "
                       f"{result.direction} {result.angle_deg:g} deg at {result.speed_mm_s:g} mm/s",
                       "dx (forward at the start) [mm]", "dy (left at the start) [mm]")


def plot_umbmark(result: Any, path: str | Path, title: str) -> Path:
    """UMBmark end points per direction, their centres of gravity and the r_cw / r_ccw circles
    (the circle about the start through each centre of gravity)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 7))
    u = result
    for direction, color, centre, radius in (("cw", "C0", u.centre_cw_mm, u.r_cw_mm),
                                             ("ccw", "C3", u.centre_ccw_mm, u.r_ccw_mm)):
        pts = [(r.ex_mm, r.ey_mm) for r in u.runs if r.direction == direction]
        if not pts:
            continue
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", color=color, ms=5, alpha=0.7,
                label=f"{direction.upper()} runs ({len(pts)})")
        ax.plot([centre[0]], [centre[1]], "X", color=color, ms=11, mec="k",
                label=f"centre of gravity {direction.upper()} ({centre[0]:.1f}, {centre[1]:.1f})")
        ax.add_patch(plt.Circle((0.0, 0.0), radius, fill=False, color=color, ls="--",
                                label=f"r_{direction} = {radius:.1f} mm"))
    ax.plot([0.0], [0.0], "k+", ms=14, label="start / end target")
    return _save_plane(fig, ax, path, title, "ex [mm]", "ey [mm]")
