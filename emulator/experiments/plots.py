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


def plot_trajectories(
    runs: Sequence[tuple[str, Sequence[Sample]]], path: str | Path, title: str
) -> Path:
    """Truth (solid) and host estimate (dashed) of each run, in the world frame, in mm."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 7))
    for i, (label, samples) in enumerate(runs):
        color = f"C{i % 10}"
        ax.plot([s.true_x_m * 1000 for s in samples], [s.true_y_m * 1000 for s in samples],
                color=color, lw=1.6, label=f"{label} truth")
        ax.plot([s.est_x_m * 1000 for s in samples], [s.est_y_m * 1000 for s in samples],
                color=color, lw=1.0, ls="--", label=f"{label} estimate")
    if runs and runs[0][1]:
        s0 = runs[0][1][0]
        ax.plot([s0.true_x_m * 1000], [s0.true_y_m * 1000], "ko", ms=5, label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    out = Path(path)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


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
    out = Path(path)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out
