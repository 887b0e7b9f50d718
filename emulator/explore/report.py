"""What an exploration found, as the user reads and pastes it, and the files under ``--out``.

The minimal schedule comes as a ``robot-emu run ... --fault ...`` command and as a
scenario file (the user's scenario with the faults appended as ``[[faults]]`` tables), with
the run's JSON, what the property evaluated to, and the counts of the search.
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path
from typing import Any

from emulator.explore.search import SearchResult
from emulator.faults import format_fault_flag, format_fault_table
from emulator.strategies import Fault

COMMAND_FILE = "command.txt"
SCENARIO_FILE = "minimal.toml"
RUN_FILE = "run.json"
SUMMARY_FILE = "explore.json"
RECORD_FILE = "minimal.mcap"
PLOT_FILE = "minimal.png"
WALL_KEYS = ("wall_time_s", "realtime_factor")  # what differs between two runs of one job


def same_run(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Whether two reports are of the same run (all but the wall clock and the script's
    path, which is a worker's copy)."""
    def plain(r: dict[str, Any]) -> dict[str, Any]:
        return {k: v for k, v in r.items() if k not in (*WALL_KEYS, "script")}

    return plain(a) == plain(b)


def run_command(schedule: list[Fault], *, scenario: str | None, script: str | None,
                seed: int) -> str:
    """The ``robot-emu run`` command that replays ``schedule``, ready to paste."""
    args = ["robot-emu", "run"]
    if scenario is not None:
        args.append(scenario)
    args += ["--seed", str(seed)]
    if script is not None:
        args += ["--script", script]
    for kind, params in schedule:
        args += ["--fault", format_fault_flag(kind, params)]
    return " ".join(shlex.quote(a) for a in args)


def scenario_text(schedule: list[Fault], scenario: str | None) -> str:
    """The user's scenario file (or the defaults) with the schedule's faults in it."""
    base = Path(scenario).read_text(encoding="utf-8") if scenario is not None else ""
    head = (f"# {scenario} with the faults robot-emu explore found\n" if scenario is not None
            else "# the default robot with the faults robot-emu explore found\n")
    body = "\n".join(format_fault_table(kind, params) for kind, params in schedule)
    if base:
        base += ("\n" if not base.endswith("\n") else "") + "\n"
    return base + head + body


def faults_json(schedule: list[Fault] | None) -> list[dict[str, Any]] | None:
    if schedule is None:
        return None
    return [{"kind": kind, "params": params, "flag": format_fault_flag(kind, params)}
            for kind, params in schedule]


def summary(found: SearchResult, *, prop: str, config: dict[str, Any], scenario: str | None,
            script: str | None, seed: int, out: Path | None) -> dict[str, Any]:
    """Everything the search found, as the ``--json`` object."""
    p = found.progress
    d: dict[str, Any] = {
        "property": prop,
        "violated": found.minimal is not None,
        **config,
        "span_s": list(found.span_s),
        "tried": p.tried,
        "generation_runs": p.tried - p.shrink_runs,
        "shrink_runs": p.shrink_runs,
        "shrink_steps": p.shrink_steps,
        "found_at": p.found_at,
        "budget_spent": found.budget_spent or p.tried >= config["budget"],
        "notes": found.notes,
        "first_failing": faults_json(found.first_failing),
        "minimal": None,
    }
    if found.minimal is not None:
        assert found.verdict is not None
        d["minimal"] = {
            "faults": faults_json(found.minimal),
            "command": run_command(found.minimal, scenario=scenario, script=script, seed=seed),
            "property": found.verdict.as_dict(),
            "run": found.minimal_result,
        }
    if out is not None:
        d["out"] = str(out)
    return d


def write(d: dict[str, Any], found: SearchResult, out: Path, scenario: str | None,
          seed: int, script: str | None) -> dict[str, str]:
    """The files under ``out``: the reproducer when there is one, the summary always (an
    older reproducer in ``out`` is removed: it would answer another search)."""
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, str] = {}
    for name in (COMMAND_FILE, SCENARIO_FILE, RUN_FILE):
        (out / name).unlink(missing_ok=True)
    if found.minimal is None:  # the replay's files are of an older search
        for name in (RECORD_FILE, PLOT_FILE):
            (out / name).unlink(missing_ok=True)
    else:
        m = d["minimal"]
        files["command"] = _put(out / COMMAND_FILE, m["command"] + "\n")
        files["scenario"] = _put(out / SCENARIO_FILE, scenario_text(found.minimal, scenario))
        files["run"] = _put(out / RUN_FILE, json.dumps(m["run"], indent=2) + "\n")
        again = ["robot-emu", "run", files["scenario"], "--seed", str(seed)]
        if script is not None:
            again += ["--script", script]
        m["scenario_command"] = " ".join(shlex.quote(a) for a in again)
        for what, name in (("plot", PLOT_FILE), ("record", RECORD_FILE)):
            if (out / name).exists():
                files[what] = str(out / name)
    files["summary"] = str(out / SUMMARY_FILE)
    d["files"] = files
    _put(out / SUMMARY_FILE, json.dumps(d, indent=2) + "\n")
    return files


def _put(path: Path, text: str) -> str:
    path.write_text(text, encoding="utf-8")
    return str(path)


def text(d: dict[str, Any]) -> str:
    """The summary as the terminal shows it."""
    lines = [f"robot-emu explore: property {d['property']!r}, seed {d['seed']}, "
             f"budget {d['budget']}, kinds {', '.join(d['kinds'])}, at most {d['max_faults']} "
             f"fault{'s' if d['max_faults'] != 1 else ''} in {d['span_s'][0]:g}..{d['span_s'][1]:g} s"]
    if d["minimal"] is None:
        lines.append(f"no violation: {d['tried']} schedules tried, the property held for each")
    else:
        m = d["minimal"]
        lines.append(f"violated: first by schedule {d['found_at']} of {d['tried']} tried; "
                     f"shrunk in {d['shrink_steps']} steps ({d['shrink_runs']} shrink runs)")
        n = len(m["faults"])
        lines.append(f"minimal schedule: {n} fault{'s' if n != 1 else ''}"
                     + "".join(f"\n  {f['flag']}" for f in m["faults"]))
        prop = m["property"]
        names = ", ".join(f"{k} = {v!r}" for k, v in prop["names"].items())
        lines.append(f"property: {prop['value']!r}" + (f" ({names})" if names else ""))
        run = m["run"]
        lines.append(f"run: outcome {run.get('outcome')}"
                     + (f" ({run['reason']})" if run.get("reason") else ""))
        if not m.get("reproduced", True):
            lines.append("WARNING: the replay of the minimal schedule gave another result")
        lines.append(f"reproduce: {m['command']}")
        if "scenario_command" in m:
            lines.append(f"       or: {m['scenario_command']}")
    lines += [f"note: {n}" for n in d["notes"]]
    for what, path in d.get("files", {}).items():
        lines.append(f"{what}: {path}")
    return "\n".join(lines)
