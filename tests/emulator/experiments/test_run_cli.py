"""robot-emu run: the README's main job, as a user runs it."""

import json

import pytest
from click.testing import CliRunner

from emulator.cli import main

SHORT = "FORWARD(200, 100)\nBRAKE()\nDELAY_MS(200)\nLEFT(90, 50)\nSTOP()\n"


@pytest.fixture
def short_script(tmp_path):
    p = tmp_path / "short.txt"
    p.write_text(SHORT)
    return p


def run(args):
    return CliRunner().invoke(main, args, catch_exceptions=False)


def test_default_run_meets_the_thesis_goal(tmp_path):
    plot = tmp_path / "square.png"
    res = run(["run", "--json", "--plot", str(plot)])
    assert res.exit_code == 0, res.output
    r = json.loads(res.output)
    for key in ("sim_time_s", "wall_time_s", "realtime_factor", "truth", "estimate", "error",
                "faults", "link"):
        assert key in r
    assert set(r["truth"]) == {"x_m", "y_m", "heading_deg"} == set(r["estimate"])
    assert set(r["error"]) == {"position_m", "heading_deg"}
    assert r["commands"] == 16 and r["sim_time_s"] > 60
    assert r["goal"]["met"], r["goal"]
    # a square brings the robot back near its start
    assert abs(r["truth"]["x_m"]) < 0.2 and abs(r["truth"]["y_m"]) < 0.2
    assert plot.stat().st_size > 10_000


def test_same_seed_same_result_and_other_seed_differs(short_script):
    a = json.loads(run(["run", "--json", "--script", str(short_script), "--seed", "3"]).output)
    b = json.loads(run(["run", "--json", "--script", str(short_script), "--seed", "3"]).output)
    c = json.loads(run(["run", "--json", "--script", str(short_script), "--seed", "4"]).output)
    assert (a["truth"], a["estimate"], a["link"]) == (b["truth"], b["estimate"], b["link"])
    assert a["truth"] != c["truth"]


def test_faults_are_reported_and_survived(short_script):
    res = run(["run", "--json", "--script", str(short_script),
               "--fault", "corrupt:address=0x10,direction=response,rate=0.05",
               "--fault", "nack:address=0x11,start_s=16,duration_s=0.3"])
    assert res.exit_code == 0, res.output
    r = json.loads(res.output)
    hits = [f for f in r["faults"] if f["kind"] == "corrupt"]
    assert hits and all(f["time_s"] >= 0 for f in hits)
    assert r["link"]["motor"]["rereads"] >= len(hits) * 0.5
    assert any(f["kind"] == "nack" and f["time_s"] >= 16 for f in r["faults"])
    assert r["error"]["position_m"] < 0.1


def test_human_output(short_script):
    res = run(["run", "--script", str(short_script)])
    assert res.exit_code == 0
    assert "truth" in res.output and "estimate" in res.output and "thesis goal" in res.output
    # no fault, yet NACKs: the report says they were the start-up polls of booting modules
    assert "faults: none injected" in res.output
    assert "at start-up: the host polling the booting module" in res.output


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "--fault", "corrupt:address"], "not key=value"),
        (["run", "--fault", "teleport:x=1"], "unknown fault 'teleport'"),
        (["run", "--fault", "corrupt:address=0x10,rate=2"], "rate"),
        (["run", "--seed", "-1"], "seed"),
        (["run", "--script", "/no/such/script.txt"], "does not exist"),
    ],
)
def test_bad_flags_are_one_clear_line(args, message):
    res = CliRunner().invoke(main, args)
    assert res.exit_code != 0
    assert message in res.output
    assert "Traceback" not in res.output


def test_bad_scenario_names_key_and_file(tmp_path):
    sc = tmp_path / "bad.toml"
    sc.write_text("[wheels]\ndiameters_mm = [114, 114, 114]\n")
    res = CliRunner().invoke(main, ["run", str(sc)])
    assert res.exit_code == 1
    assert "wheels.diameters_mm" in res.output and "bad.toml" in res.output


def test_bad_script_is_rejected_before_anything_moves(tmp_path):
    p = tmp_path / "bad.txt"
    p.write_text("FORWARD(100, 100)\nJUMP(3)\n")
    res = CliRunner().invoke(main, ["run", "--script", str(p)])
    assert res.exit_code == 1
    assert "bad.txt:2" in res.output


def test_scenario_faults_table(tmp_path, short_script):
    sc = tmp_path / "faulty.toml"
    sc.write_text("[[faults]]\ntype = \"nack\"\naddress = 0x10\nstart_s = 16.0\nduration_s = 0.2\n")
    r = json.loads(run(["run", str(sc), "--json", "--script", str(short_script)]).output)
    assert any(f["kind"] == "nack" for f in r["faults"])
