"""The same host runs the same mission on v1, v2 and mixed modules (protocol-v2.md section 2):
it discovers each module's version; the CHK bytes differ, and the reads that guard them."""

import json

import pytest
from click.testing import CliRunner

from emulator.cli import main

SHORT = "FORWARD(200, 100)\nBRAKE()\nDELAY_MS(200)\nLEFT(90, 50)\nSTOP()\n"


def run_on(tmp_path, motor: int, sensor: int) -> dict:
    script = tmp_path / "short.txt"
    script.write_text(SHORT)
    sc = tmp_path / f"m{motor}s{sensor}.toml"
    sc.write_text(f"[motor_controller]\nprotocol = {motor}\n[sensor_module]\nprotocol = {sensor}\n")
    res = CliRunner().invoke(main, ["run", str(sc), "--json", "--seed", "3", "--script", str(script)],
                             catch_exceptions=False)
    assert res.exit_code == 0, res.output
    return json.loads(res.output)


@pytest.mark.timeout(120)
def test_one_host_runs_the_mission_on_v1_v2_and_mixed_modules(tmp_path):
    runs = {(m, s): run_on(tmp_path, m, s) for m, s in ((1, 1), (2, 2), (1, 2), (2, 1))}
    base = runs[(1, 1)]
    for key, r in runs.items():
        # the same mission: the frames differ in their CHK, and in what the host reads to guard
        # them (docs/protocol.md, "Defence in depth": a v2 GET_ENCODERS answer's confirm read,
        # a second v1 IDENTIFY answer), which moves the timing by a few ms
        assert r["outcome"] == "completed", key
        for pose in ("truth", "estimate"):
            a, b = r[pose], base[pose]
            assert abs(a["x_m"] - b["x_m"]) < 0.005 and abs(a["y_m"] - b["y_m"]) < 0.005, (key, pose)
            assert abs(a["heading_deg"] - b["heading_deg"]) < 0.5, (key, pose)
        for name, version in zip(("motor", "sensor"), key, strict=True):
            link = r["link"][name]
            assert link["version"] == version, (key, name)
            # a version 1 module's start IDENTIFY is one more v1 exchange taken like discovery
            assert link["discoveries"] == 3 - version and link["rediscoveries"] == 0, (key, name)
            assert link["resends"] == 0 and link["rereads"] == 0, (key, name)
            assert (link["confirm_reads"] > 0) == (name == "motor" and version == 2), (key, name)
