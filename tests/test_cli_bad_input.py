"""Bad input to the command lines: one clear line naming the bad value, a non-zero exit,
never a traceback, a hang or a NaN in the output. Through the real CLIs (in process)."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from emulator.cli import main as robot_emu
from host.cli import main as robot_host
from host.conformance.cli import main as robot_conformance

BAD_UTF8 = "bad_utf8.txt"
BAD_SCRIPT = "bad_script.txt"
SPEC = "spec.toml"
HUGE_SPEC = "huge.toml"
NOT_PARQUET = "notes.parquet"

# (cli, argv, the bad value the error line must name)
CASES = [
    ("emu", ["experiment", "drift", "--t", "nan"], "nan"),
    ("emu", ["experiment", "drift", "--t", "inf"], "inf"),
    ("emu", ["experiment", "drift", "--t", "-1"], "-1"),
    ("emu", ["experiment", "drift", "--t", "1e9"], "1e9"),
    ("emu", ["experiment", "drift", "--t", "abc"], "abc"),
    ("emu", ["experiment", "drift", "--beta", "nan"], "nan"),
    ("emu", ["experiment", "drift", "--n", "0"], "0"),
    ("emu", ["experiment", "drift", "--n", "1000000"], "1000000"),
    ("emu", ["experiment", "straight", "--v", "nan"], "nan"),
    ("emu", ["experiment", "straight", "--s", "inf"], "inf"),
    ("emu", ["experiment", "straight", "--v", "0"], "0"),
    ("emu", ["experiment", "rotate", "--correction", "nan"], "nan"),
    ("emu", ["experiment", "rotate", "--angle", "-inf"], "-inf"),
    ("emu", ["experiment", "rotate", "--speed", "-5"], "-5"),
    ("emu", ["experiment", "square", "--side", "nan"], "nan"),
    ("emu", ["experiment", "square", "--speed", "inf"], "inf"),
    ("emu", ["experiment", "square", "--seed", "-3"], "-3"),
    ("emu", ["run", "--seed", "-1"], "-1"),
    ("emu", ["run", "--calibration-samples", "0"], "0"),
    ("emu", ["run", "--on-power-loss", "maybe"], "maybe"),
    ("emu", ["run", "--method", "magic"], "magic"),
    ("emu", ["run", "--script", "no_such_script.txt"], "no_such_script.txt"),
    ("emu", ["run", "--script", BAD_UTF8], "UTF-8"),
    ("emu", ["run", "--script", BAD_SCRIPT], "'abc'"),
    ("emu", ["run", "--fault", "no_such_fault:x=1"], "no_such_fault"),
    ("host", ["--emulated", "--json", "run", "--correction", "nan", "square.txt"], "nan"),
    ("host", ["--emulated", "--json", "run", "--correction", "0", "square.txt"], "0"),
    ("host", ["--emulated", "--json", "run", "--correction", "-1", "square.txt"], "-1"),
    ("host", ["--emulated", "--json", "run", "--correction", "1e9", "square.txt"], "1e9"),
    ("host", ["--emulated", "--json", "run", "--correction", "inf", "square.txt"], "inf"),
    ("host", ["--emulated", "--json", "run", "--correction", "x", "square.txt"], "x"),
    ("host", ["--emulated", "run", "--calibration-samples", "0", "square.txt"], "0"),
    ("host", ["--emulated", "run", "--on-power-loss", "later", "square.txt"], "later"),
    ("host", ["--emulated", "run", "no_such_script.txt"], "no_such_script.txt"),
    ("host", ["--emulated", "run", BAD_UTF8], "UTF-8"),
    ("host", ["--emulated", "run", BAD_SCRIPT], "'abc'"),
    ("host", ["--emulated", "--seed", "-1", "identify"], "-1"),
    ("host", ["--bus", "-1", "identify"], "-1"),
    ("host", ["--emulated", "calibrate", "-n", "0"], "0"),
    ("host", ["--seed", "3", "identify"], "--seed"),
    # files the command would write: their directory is checked before any run
    ("emu", ["run", "--plot", "/no/such/dir/x.png"], "/no/such/dir"),
    ("emu", ["run", "--capture", "/no/such/dir/x.pcap"], "/no/such/dir"),
    ("emu", ["run", "--record", "/no/such/dir/x.mcap"], "/no/such/dir"),
    ("emu", ["experiment", "drift", "--csv", "/no/such/dir/x.csv"], "/no/such/dir"),
    ("emu", ["experiment", "square", "--paths", "/no/such/dir/x.png"], "/no/such/dir"),
    ("emu", ["campaign", "run", SPEC, "--out", "/no/such/dir/r.parquet"], "/no/such/dir"),
    ("emu", ["campaign", "report", "r.parquet", "--plot", "/no/such/dir/x.png"], "/no/such/dir"),
    # results files that are not there, or not Parquet
    ("emu", ["campaign", "report", "missing.parquet"], "missing.parquet"),
    ("emu", ["campaign", "report", NOT_PARQUET], "not a campaign results file"),
    ("emu", ["campaign", "run", SPEC, "--out", NOT_PARQUET], "not a campaign results file"),
    ("emu", ["campaign", "run", HUGE_SPEC, "--out", "r.parquet"], "seeds.count"),
    ("emu", ["campaign", "run", SPEC, "--out", "r.parquet", "--scheduler", "tcp://127.0.0.1:9"],
     "tcp://127.0.0.1:9"),
    ("conf", ["--emulated", "--tolerance-ms", "nan"], "nan"),
    ("conf", ["--bus", "97"], "/dev/i2c-97"),
    ("conf", ["--emulated", "--junit", "/no/such/dir/j.xml"], "/no/such/dir"),
]


@pytest.mark.timeout(60)
@pytest.mark.parametrize(("cli", "argv", "bad"), CASES, ids=[" ".join(c[1]) for c in CASES])
def test_bad_input_gets_one_clear_line(cli: str, argv: list[str], bad: str, tmp_path: Path,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / BAD_UTF8).write_bytes(b"FORWARD(100, 100)\n\xff\xfe\n")
    (tmp_path / BAD_SCRIPT).write_text("FORWARD(100, 100)\nFORWARD(abc, 100)\n")
    (tmp_path / SPEC).write_text('seeds = [0]\n[[variant]]\nname = "a"\n')
    (tmp_path / HUGE_SPEC).write_text('seeds = { start = 0, count = 100000000000 }\n'
                                      '[[variant]]\nname = "a"\n')
    (tmp_path / NOT_PARQUET).write_text("not a table\n")
    main = {"emu": robot_emu, "host": robot_host, "conf": robot_conformance}[cli]
    res = CliRunner().invoke(main, ["--state-file", str(tmp_path / "s.json"), *argv]
                             if cli == "host" else argv)
    out = res.output
    assert res.exit_code not in (0, None), out
    assert "Traceback" not in out
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    errors = [ln for ln in out.splitlines() if "error" in ln.lower()]
    assert len(errors) == 1, out
    assert bad in errors[0], out
    assert "NaN" not in out


@pytest.mark.timeout(120)
@pytest.mark.parametrize("worker", ["0", "1"])
def test_a_recording_on_a_full_disk_is_one_line_after_the_report(worker: str) -> None:
    # the SDK warns once per message it cannot write (tens of thousands of lines): kept off
    # the terminal, the first one is the error, and the run's report is not lost
    res = CliRunner().invoke(robot_emu, ["run", "--record", "/dev/full"],
                             env={"ROBOT_FIL_RECORD_WORKER": worker})
    assert res.exit_code == 1, res.output
    assert "outcome: completed" in res.output
    errors = [ln for ln in res.output.splitlines() if ln.startswith("Error")]
    assert errors == ["Error: cannot write the recording /dev/full: No space left on device; "
                      "the file is incomplete"], res.output
    assert "McapError" not in res.output and len(res.output.splitlines()) < 30


@pytest.mark.timeout(60)
def test_a_bad_record_worker_setting_is_one_line_before_the_run() -> None:
    res = CliRunner().invoke(robot_emu, ["run", "--record", "x.mcap"],
                             env={"ROBOT_FIL_RECORD_WORKER": "2"})
    assert res.exit_code == 1
    assert res.output.splitlines() == ["Error: ROBOT_FIL_RECORD_WORKER must be 0 (write in this "
                                       "process) or 1 (in a worker process), not '2'"]
