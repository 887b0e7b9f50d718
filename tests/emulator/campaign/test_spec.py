from __future__ import annotations

import tomllib
from pathlib import Path

import pytest
from click.testing import CliRunner

from emulator.campaign.spec import SpecError, load_spec, spec_from_dict
from emulator.cli import main


def _spec(tmp_path: Path, data: dict) -> object:
    (tmp_path / "leg.txt").write_text("FORWARD(100, 100)\nSTOP()\n")
    return spec_from_dict(data, file="t.toml", base_dir=tmp_path)


def test_every_variant_seed_pair_is_one_run(tmp_path: Path) -> None:
    spec = _spec(tmp_path, {
        "seeds": {"start": 5, "count": 3},
        "script": "leg.txt",
        "variant": [
            {"name": "clean"},
            {"name": "corrupt", "faults": ["corrupt:address=0x10,direction=response,rate=0.01"],
             "scenario": {"motor": {"friction_nm": 0.02}}},
        ],
    })
    jobs = spec.jobs()
    assert [(j.variant, j.seed) for j in jobs] == [
        ("clean", 5), ("clean", 6), ("clean", 7), ("corrupt", 5), ("corrupt", 6), ("corrupt", 7)]
    corrupt = jobs[3]
    assert corrupt.faults == [("corrupt", {"address": 0x10, "direction": "response", "rate": 0.01})]
    assert corrupt.scenario.motor.friction_nm == 0.02
    assert jobs[0].scenario.motor.friction_nm != 0.02
    # inline overrides sit on the embedded default, which keeps its own choices
    assert corrupt.scenario.arena.walls is True
    assert corrupt.script_text == "FORWARD(100, 100)\nSTOP()\n"
    assert jobs[0].digest != corrupt.digest and jobs[0].digest == jobs[1].digest


def test_default_script_is_the_shipped_square_and_one_default_variant(tmp_path: Path) -> None:
    spec = _spec(tmp_path, {"seeds": [1, 2]})
    assert [v.name for v in spec.variants] == ["default"]
    assert spec.jobs()[0].script_name == "square.txt"


def test_experiment_options_merge_per_variant_and_use_the_cli_types(tmp_path: Path) -> None:
    spec = _spec(tmp_path, {
        "seeds": [0],
        "experiment": {"name": "square", "side_mm": 300},
        "variant": [{"name": "slow", "experiment": {"speed_mm_s": 50}},
                    {"name": "fast", "experiment": {"speed_mm_s": "200"}}],
    })
    slow, fast = spec.jobs()
    assert (slow.experiment, slow.options) == ("square", {"side_mm": 300.0, "speed_mm_s": 50.0})
    assert fast.options["speed_mm_s"] == 200.0 and slow.digest != fast.digest


def test_scenario_file_is_relative_to_the_spec(tmp_path: Path, make_spec) -> None:
    (tmp_path / "robot.toml").write_text("[motor]\nfriction_nm = 0.03\n")
    path = make_spec('seeds = [0]\n[[variant]]\nname = "a"\nscenario = "robot.toml"\n')
    assert load_spec(path).jobs()[0].scenario.motor.friction_nm == 0.03


BAD = [
    ({}, "seeds", "missing"),
    ({"seeds": []}, "seeds", "non-empty"),
    ({"seeds": [0, -1]}, "seeds[1]", "integer in [0, 4294967295]"),
    ({"seeds": [0, 2**32]}, "seeds[1]", "integer in [0, 4294967295]"),
    ({"seeds": [1, 1]}, "seeds", "twice"),
    ({"seeds": {"start": 0}}, "seeds.count", "integer in [1, 1000000]"),
    ({"seeds": {"start": 0, "count": 10**11}}, "seeds.count", "integer in [1, 1000000]"),
    ({"seeds": {"start": 2**32 - 2, "count": 3}}, "seeds", "above the largest seed"),
    ({"seeds": list(range(1_000_001))}, "seeds", "at most 1000000"),
    ({"seeds": {"start": 0, "count": 2, "step": 1}}, "seeds.step", "unknown key"),
    ({"seeds": [0], "sedes": 1}, "sedes", "unknown key"),
    ({"seeds": [0], "run_timeout_s": 0}, "run_timeout_s", "> 0"),
    ({"seeds": [0], "run_timeout_s": "long"}, "run_timeout_s", "> 0"),
    ({"seeds": [0], "script": "nope.txt"}, "script", "cannot read script"),
    ({"seeds": [0], "script": "bad.txt"}, "script", "bad.txt"),
    ({"seeds": [0], "script": "leg.txt", "experiment": {"name": "drift"}}, "experiment", "either"),
    ({"seeds": [0], "experiment": {"name": "spin"}}, "experiment.name", "drift, straight"),
    ({"seeds": [0], "experiment": {"name": "straight", "v_mm_s": 5000}}, "experiment.v_mm_s",
     "range"),
    ({"seeds": [0], "experiment": {"name": "straight", "speed": 5}}, "experiment.speed",
     "unknown option"),
    ({"seeds": [0], "experiment": {"name": "rotate", "direction": "up"}},
     "experiment.direction", "up"),
    ({"seeds": [0], "method": "magic"}, "method", "thesis, fusion"),
    ({"seeds": [0], "variant": []}, "variant", "one or more"),
    ({"seeds": [0], "variant": [{"faults": []}]}, "variant[0].name", "non-empty"),
    ({"seeds": [0], "variant": [{"name": "a"}, {"name": "a"}]}, "variant[1].name", "twice"),
    ({"seeds": [0], "variant": [{"name": "a", "fault": []}]}, "variant[0].fault", "unknown key"),
    ({"seeds": [0], "variant": [{"name": "a", "faults": "nack:address=16"}]},
     "variant[0].faults", "list"),
    ({"seeds": [0], "variant": [{"name": "a", "faults": ["corupt:address=16"]}]},
     "variant[0].faults[0]", "unknown fault"),
    ({"seeds": [0], "variant": [{"name": "a", "faults": ["corrupt:address=0x10,rte=1"]}]},
     "variant[0].faults[0]", "rte"),
    ({"seeds": [0], "variant": [{"name": "a", "faults": ["corrupt:address=0x10,rate=2"]}]},
     "variant[0].faults[0]", "rate"),
    ({"seeds": [0], "variant": [{"name": "a", "scenario": {"motor": {"k_t": 1}}}]},
     "variant[0].scenario.motor.k_t", "unknown"),
    ({"seeds": [0], "variant": [{"name": "a", "scenario": {"wheels": {"diameters_mm": "x"}}}]},
     "variant[0].scenario.wheels.diameters_mm", ""),
    ({"seeds": [0], "variant": [{"name": "a", "scenario": "missing.toml"}]},
     "variant[0].scenario", "cannot read scenario file"),
    ({"seeds": [0], "variant": [{"name": "a", "scenario": 3}]}, "variant[0].scenario",
     "file path or a table"),
]


@pytest.mark.parametrize("data, key, words", BAD, ids=[b[1] + ":" + b[2] for b in BAD])
def test_bad_spec_names_the_key(tmp_path: Path, data: dict, key: str, words: str) -> None:
    (tmp_path / "bad.txt").write_text("FORWARD(100)\nJUMP()\n")
    with pytest.raises(SpecError) as exc:
        _spec(tmp_path, data)
    assert exc.value.key.startswith(key), str(exc.value)
    assert words in str(exc.value)
    assert str(exc.value).startswith("t.toml: ") and "\n" not in str(exc.value)


@pytest.mark.parametrize("text, words", [
    ("seeds = [0\n", "not valid TOML"),
    ('seeds = [0]\n[[variant]]\nname = "a"\nfaults = ["nack:adress=16"]\n', "variant[0].faults[0]"),
])
def test_cli_bad_spec_is_one_line_and_nonzero_exit(tmp_path: Path, make_spec, text: str,
                                                  words: str) -> None:
    spec = make_spec(text)
    r = CliRunner().invoke(main, ["campaign", str(spec), "--out", str(tmp_path / "r.parquet")])
    assert r.exit_code != 0
    err = r.output.strip().splitlines()
    assert len(err) == 1 and words in err[0] and "Traceback" not in r.output
    assert not (tmp_path / "r.parquet").exists()


def test_cli_needs_out_and_rejects_workers_with_scheduler(make_spec) -> None:
    spec = make_spec('seeds = [0]\nscript = "leg.txt"\n')
    r = CliRunner().invoke(main, ["campaign", str(spec)])
    assert r.exit_code == 2 and "--out" in r.output
    r = CliRunner().invoke(main, ["campaign", str(spec), "--out", "r.parquet", "--workers", "2",
                                  "--scheduler", "tcp://127.0.0.1:1"])
    assert r.exit_code == 2 and "--workers" in r.output


def test_shipped_speed_sweep_is_valid() -> None:
    spec = load_spec(Path(__file__).parents[3] / "docs" / "campaigns" / "square_speed_sweep.toml")
    speeds = [j.options["speed_mm_s"] for j in spec.jobs() if j.seed == spec.seeds[0]]
    assert speeds == sorted(speeds) and len(set(speeds)) >= 4


def test_shipped_v1_vs_v2_same_seeds_and_fault_mixes() -> None:
    """The spec differs by ``protocol`` only, and loads: both versions exist."""
    path = Path(__file__).parents[3] / "docs" / "campaigns" / "v1_vs_v2_corruption.toml"
    data = tomllib.loads(path.read_text())
    by_version: dict[int, list] = {1: [], 2: []}
    for v in data["variant"]:
        versions = {v["scenario"][m]["protocol"] for m in ("motor_controller", "sensor_module")}
        assert len(versions) == 1
        by_version[versions.pop()].append(v.get("faults", []))
    assert by_version[1] == by_version[2] and len(by_version[1]) >= 2
    spec = load_spec(path)
    assert len(spec.variants) == len(data["variant"])
