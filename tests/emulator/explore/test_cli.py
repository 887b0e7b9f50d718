"""robot-emu explore end to end on short runs: exit codes, the reproducer, runs on Dask."""

import io
import json
import shlex

import pytest
from click.testing import CliRunner

from emulator.cli import main
from emulator.explore.cli import ProgressLine
from emulator.explore.runs import Runs
from emulator.explore.search import Progress

LEG = "FORWARD(100, 100)\nSTOP()\n"  # a run of about a second of CPU (pure)
RESENDS = ["--property", "link.motor.resends == 0", "--kinds", "corrupt", "--max-faults", "2",
           "--budget", "25", "--seed", "4"]


@pytest.fixture(scope="module")
def leg(tmp_path_factory):
    p = tmp_path_factory.mktemp("explore") / "leg.txt"
    p.write_text(LEG)
    return p


def explore(args):
    return CliRunner().invoke(main, ["explore", *args])


def plain(d):
    """A result without what depends on the wall clock or on where it was written."""
    if isinstance(d, dict):
        return {k: plain(v) for k, v in d.items()
                if k not in ("wall_time_s", "realtime_factor", "out", "files", "workers",
                             "scenario_command")}
    return [plain(v) for v in d] if isinstance(d, list) else d


@pytest.fixture(scope="module")
def found(leg, tmp_path_factory):
    out = tmp_path_factory.mktemp("found") / "d"
    res = explore([*RESENDS, "--script", str(leg), "--out", str(out), "--json", "--record"])
    return res, out


@pytest.mark.parametrize("args, message", [
    (["--property", "__import__('os').system('true')"],
     "the call __import__('os').system(...) is not allowed"),
    (["--property", "__import__('os')"], "the call __import__(...) is not allowed"),
    (["--property", "error.__class__"], "the attribute '__class__' is not allowed"),
    (["--property", "outcome =="], "is not an expression"),
    (["--property", "no_such_module_xyz:f"], "cannot import 'no_such_module_xyz'"),
    (["--property", "outcome == 'completed'", "--kinds", "corupt"], "unknown fault 'corupt'"),
    (["--property", "outcome == 'completed'", "--kinds", ","], "--kinds is empty"),
    (["--property", "outcome == 'completed'", "--workers", "2", "--scheduler", "tcp://x:1"],
     "--workers is for a local cluster"),
    (["--property", "outcome == 'completed'", "--budget", "0"], "--budget"),
    (["--property", "outcome == 'completed'", "--script", "/no/such.txt"], "does not exist"),
    (["--property", "outcome == 'completed'", "--out", "/dev/null/d"], "--out /dev/null/d"),
])
def test_bad_input_is_one_line_and_exit_2_before_any_run(args, message, tmp_path, monkeypatch):
    def no_run(self, schedule):
        raise AssertionError("a run started")

    monkeypatch.setattr(Runs, "result", no_run)
    res = explore(["--out", str(tmp_path / "d"), *args])  # an --out in args wins
    assert res.exit_code == 2, res.output
    assert message in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "d").exists()


@pytest.mark.timeout(600)
def test_a_violation_exits_1_with_a_reproducer_that_reproduces(found, leg):
    res, out = found
    assert res.exit_code == 1, res.output
    d = json.loads(res.stdout)
    m = d["minimal"]
    assert [f["params"]["address"] for f in m["faults"]] == [0x10]
    assert m["property"] == {"holds": False, "value": False,
                             "names": {"link.motor.resends": m["run"]["link"]["motor"]["resends"]}}
    assert d["tried"] <= 25 and d["shrink_runs"] == d["tried"] - d["generation_runs"]
    assert m["reproduced"] is True
    for name in ("command.txt", "minimal.toml", "run.json", "explore.json", "minimal.mcap",
                 "minimal.png"):
        assert (out / name).exists(), name
    # the pasted command and the scenario file give the same run
    pasted = shlex.split((out / "command.txt").read_text())
    assert pasted[:2] == ["robot-emu", "run"]
    again = CliRunner().invoke(main, [*pasted[1:], "--json"])
    assert again.exit_code == 0, again.output
    assert json.loads(again.stdout)["link"]["motor"]["resends"] > 0
    assert plain(json.loads(again.stdout)) == plain(m["run"])
    from_file = CliRunner().invoke(main, ["run", str(out / "minimal.toml"), "--seed", "4",
                                          "--script", str(leg), "--json"])
    r = json.loads(from_file.stdout)
    assert r["link"] == m["run"]["link"] and r["error"] == m["run"]["error"]


@pytest.mark.timeout(600)
def test_runs_on_dask_workers_give_the_same_result(found, leg, tmp_path):
    res, _ = found
    par = explore([*RESENDS, "--script", str(leg), "--out", str(tmp_path / "p"), "--json",
                   "--workers", "2"])
    assert par.exit_code == 1, par.output
    assert plain(json.loads(par.stdout)) == plain(json.loads(res.stdout))


@pytest.mark.timeout(300)
def test_no_violation_exits_0_and_says_how_many_were_tried(leg, tmp_path):
    res = explore(["--property", "outcome == 'completed' or reason is not None",
                   "--budget", "3", "--script", str(leg), "--out", str(tmp_path / "d")])
    assert res.exit_code == 0, res.output
    assert "no violation: 3 schedules tried" in res.stdout
    d = json.loads((tmp_path / "d" / "explore.json").read_text())
    assert (d["tried"], d["minimal"], d["violated"]) == (3, None, False)


def test_progress_off_a_terminal_is_a_line_every_few_seconds():
    stream, t = io.StringIO(), [0.0]
    show = ProgressLine(stream, tty=False, every_s=5.0, now=lambda: t[0])
    p = Progress(budget=10)
    for tried, at in ((1, 0.0), (2, 1.0), (3, 6.0), (4, 7.0)):
        p.tried, t[0] = tried, at
        show(p)
    p.found_at, p.shrink_runs, p.shrink_steps, t[0] = 4, 2, 1, 12.0
    show(p)
    assert stream.getvalue().splitlines() == [
        "explore: 1/10 schedules tried, no failing schedule yet",
        "explore: 3/10 schedules tried, no failing schedule yet",
        "explore: 4/10 schedules tried, failing found at 4, shrinking: 2 runs, 1 steps"]


def test_progress_on_a_terminal_is_one_line_rewritten():
    stream = io.StringIO()
    show = ProgressLine(stream, tty=True)
    p = Progress(budget=5, tried=1)
    show(p)
    p.tried = 2
    show(p)
    show.close()
    assert stream.getvalue().count("\r") == 2 and stream.getvalue().endswith("\n")
