"""robot-emu run and robot-emu experiment."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from emulator.faults import FaultError, parse_fault_flag
from emulator.scenario import ScenarioError
from host.errors import HostError

SCENARIO_ARG = click.argument("scenario", required=False,
                              type=click.Path(exists=True, dir_okay=False))


def _faults(specs: tuple[str, ...]) -> list[tuple[str, dict[str, Any]]]:
    out = []
    for spec in specs:
        try:
            out.append(parse_fault_flag(spec))
        except FaultError as e:
            raise click.BadParameter(str(e), param_hint="--fault") from None
    return out


class _Progress:
    """A progress bar on stderr for long runs; silent when stderr is not a terminal or --json."""

    def __init__(self, label: str, total: int, enabled: bool) -> None:
        self.enabled = enabled and sys.stderr.isatty()
        self.total = total
        self.label = label
        self.done = 0

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        self.done = done
        width = 30
        filled = int(width * done / max(self.total, 1))
        sys.stderr.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {done}/{self.total}")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def guarded(fn: Callable[..., None]) -> Callable[..., None]:
    """Known failures become one clear line and exit code 1 (not a traceback)."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> None:
        try:
            fn(*args, **kwargs)
        except (ScenarioError, FaultError, HostError, OSError) as e:
            raise click.ClickException(str(e)) from None

    return wrapper


@click.command("run")
@SCENARIO_ARG
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="root of every random stream")
@click.option("--script", type=click.Path(exists=True, dir_okay=False, path_type=Path),
              default=None, help="motion script (default: the shipped 900 mm square)")
@click.option("--fault", "faults", multiple=True, metavar="KIND:K=V,...",
              help="inject a fault, e.g. corrupt:address=0x10,direction=response,rate=0.01")
@click.option("--method", type=click.Choice(["thesis", "fusion"]), default="thesis",
              show_default=True, help="pose method of the host")
@click.option("--plot", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="write the truth and estimated paths to this PNG")
@click.option("--capture", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="record every bus message to this pcap file")
@click.option("--json", "as_json", is_flag=True, help="machine-readable result on stdout")
@guarded
def run_cmd(scenario: str | None, seed: int, script: Path | None, faults: tuple[str, ...],
            method: str, plot: Path | None, capture: Path | None, as_json: bool) -> None:
    """Run the host's motion script on the emulated robot and report estimate vs truth."""
    from emulator.experiments.rig import RigOptions
    from emulator.experiments.run import report_text, run_job

    fault_specs = _faults(faults)
    bar = _Progress("running", 1, not as_json)

    def on_line(i: int, total: int) -> None:
        bar.total = total
        bar.update(i)

    try:
        report, rec = run_job(scenario, seed=seed, script=script, faults=fault_specs,
                              options=RigOptions(method=method), capture=capture,
                              on_line=on_line)
    finally:
        bar.close()
    if plot is not None:
        from emulator.experiments.plots import plot_trajectories

        plot_trajectories([("run", rec.samples)], plot,
                          f"{Path(report['script']).name}, seed {seed}: truth vs host estimate")
        report["plot"] = str(plot)
    if as_json:
        click.echo(json.dumps(report, indent=2))
    else:
        click.echo(report_text(report))
        if plot is not None:
            click.echo(f"plot: {plot}")
