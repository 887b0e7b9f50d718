"""One fault schedule's run, and each schedule run once: here, or ahead on an engine.

The job is the campaign's ``RunJob`` (its scenario and script travel inside it, so a
remote Dask worker needs the project installed, not the user's files) and the result is
the run command's ``--json`` report. A run that raises or passes its wall-clock limit
still gives a result: ``outcome`` "error" or "timeout" with the one-line ``reason``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future
from typing import Any

from emulator.campaign.deadline import RunTimeout, call_with_limit
from emulator.campaign.jobs import RunJob, one_line, script_file
from emulator.strategies import Fault

Key = tuple[Any, ...]


def schedule_key(schedule: Sequence[Fault]) -> Key:
    """A hashable form of a schedule: two draws of the same faults are one run."""
    def frozen(v: Any) -> Any:
        return tuple(frozen(x) for x in v) if isinstance(v, list | tuple) else v

    return tuple((kind, tuple((k, frozen(v)) for k, v in params.items()))
                 for kind, params in schedule)


def run_schedule(job: RunJob) -> dict[str, Any]:
    """The run's report (``robot-emu run --json``); on a worker, or here."""
    from emulator.experiments.rig import RigOptions
    from emulator.experiments.run import run_job

    def run() -> dict[str, Any]:
        report, _ = run_job(job.scenario, seed=job.seed, script=script_file(job),
                            faults=job.faults, options=RigOptions(method=job.method))
        return report

    timeout = {"outcome": "timeout",
               "reason": f"over its wall-clock limit of {job.limit_s:g} s"}
    try:
        try:
            return call_with_limit(run, job.limit_s)
        except RunTimeout:
            return timeout
        except Exception as e:  # the search goes on: the result says what went wrong
            return {"outcome": "error", "reason": one_line(e)}
    except RunTimeout:  # a limit that expired just as the run returned
        return timeout


class Runs:
    """Every schedule's result, each schedule run once.

    With an executor, ``plan(order)`` names the schedules the search will ask for next
    (its generation order, known in advance: see ``search``); while the search waits for
    one, the next ``window`` of them run on the engine. A result the search never asks
    for is not counted anywhere; ``stop_ahead()`` cancels what is still pending."""

    def __init__(self, job_for: Callable[[list[Fault]], RunJob], label: str,
                 executor: Executor | None = None, window: int = 0,
                 run: Callable[[RunJob], dict[str, Any]] = run_schedule) -> None:
        self.job_for = job_for
        self.run = run  # module-level (an engine pickles it); tests give a model of a run
        self.label = label  # the script as the report names it (a worker has a copy)
        self.executor = executor
        self.window = window
        self.results: dict[Key, dict[str, Any]] = {}
        self._order: list[tuple[Key, list[Fault]]] = []
        self._position: dict[Key, int] = {}
        self._ahead: dict[Key, Future[dict[str, Any]]] = {}

    def plan(self, order: list[list[Fault]]) -> None:
        self._order = [(schedule_key(s), s) for s in order]
        self._position = {k: i for i, (k, _) in enumerate(self._order)}

    def result(self, schedule: list[Fault]) -> dict[str, Any]:
        key = schedule_key(schedule)
        if key in self.results:
            return self.results[key]
        self._top_up(key)
        fut = self._ahead.pop(key, None)
        report = fut.result() if fut is not None else self.run(self.job_for(schedule))
        if "script" in report:
            report["script"] = self.label
        self.results[key] = report
        return report

    def _top_up(self, key: Key) -> None:
        if self.executor is None or key not in self._position:
            return
        i = self._position[key]
        for k, s in self._order[i:i + 1 + self.window]:
            if k not in self.results and k not in self._ahead:
                self._ahead[k] = self.executor.submit(self.run, self.job_for(s))

    def stop_ahead(self) -> None:
        for fut in self._ahead.values():
            fut.cancel()
        self._ahead.clear()
        self._order, self._position = [], {}
