from __future__ import annotations

import json
import re
from pathlib import Path

from click.testing import CliRunner

from emulator.campaign.jobs import COLUMNS
from emulator.campaign.store import ResultStore
from emulator.cli import main

REPO = Path(__file__).resolve().parents[3]


def _results(tmp_path: Path, consolidate: bool = True) -> Path:
    out = tmp_path / "r.parquet"
    store = ResultStore(out, COLUMNS)
    for seed in range(10):
        store.append({"variant": "clean", "seed": seed, "outcome": "completed",
                      "final_position_error_m": 0.001 * (seed + 1), "fault_corruptions": 0,
                      "link_sensor_rereads": 0})
    for seed in range(4):
        fail = seed == 3
        store.append({"variant": "noisy", "seed": seed,
                      "outcome": "timeout" if fail else "completed",
                      "reason": "over its wall-clock limit of 60 s" if fail else None,
                      "final_position_error_m": None if fail else 0.1 * (seed + 1),
                      "fault_corruptions": None if fail else 10 * (seed + 1)})
    if consolidate:
        store.consolidate()
    return out


def test_report_table_per_variant_outcomes_and_distributions(tmp_path: Path) -> None:
    out = _results(tmp_path)
    png = tmp_path / "r.png"
    r = CliRunner().invoke(main, ["campaign", "report", str(out), "--plot", str(png)])
    assert r.exit_code == 0, r.output
    text = r.output
    assert "14 runs, 2 variants" in text
    assert "variant 'clean': 10 runs: 10 completed" in text
    assert "variant 'noisy': 4 runs: 3 completed, 1 timeout" in text
    assert "seed 3 timeout: over its wall-clock limit of 60 s" in text
    noisy = text.split("variant 'noisy'")[1]
    # median / p90 / max of 0.1, 0.2, 0.3 and of 10, 20, 30
    assert re.search(r"final_position_error_m\s+0\.2\s+0\.28\s+0\.3\b", noisy)
    assert re.search(r"fault_corruptions\s+20\s+28\s+30\b", noisy)
    # a counter that is zero everywhere says nothing: left out
    assert "link_sensor_rereads" not in text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_json_and_a_running_campaign_with_parts_only(tmp_path: Path) -> None:
    out = _results(tmp_path, consolidate=False)
    assert not out.exists()
    r = CliRunner().invoke(main, ["campaign", "report", str(out), "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    clean = d["variants"][0]
    assert clean["name"] == "clean" and clean["outcomes"] == {"completed": 10}
    assert clean["metrics"]["final_position_error_m"]["max"] == 0.01


def test_report_of_a_missing_or_foreign_file_is_one_line(tmp_path: Path) -> None:
    (tmp_path / "x.parquet").write_text("not parquet")
    for path in (tmp_path / "none.parquet", tmp_path / "x.parquet"):
        r = CliRunner().invoke(main, ["campaign", "report", str(path)])
        assert r.exit_code == 1 and len(r.output.strip().splitlines()) == 1, r.output
        assert "Traceback" not in r.output


def test_campaign_help_shows_both_spellings() -> None:
    r = CliRunner().invoke(main, ["campaign", "--help"])
    assert r.exit_code == 0 and "campaign SPEC.toml --out" in r.output and "report" in r.output


def test_docs_column_table_is_current() -> None:
    from emulator.campaign.docs import splice

    doc = (REPO / "docs" / "campaigns.md").read_text()
    assert splice(doc) == doc, "docs/campaigns.md is stale: python -m emulator.campaign.docs"
    assert all(f"`{c.name}`" in doc for c in COLUMNS)


def _sweep(tmp_path: Path) -> Path:
    """A square sweep's shape: its figures vary, a NACK counter is the same in every run."""
    out = tmp_path / "sweep.parquet"
    store = ResultStore(out, COLUMNS)
    for k, variant in enumerate(["50 mm/s", "300 mm/s"]):
        for seed in range(3):
            store.append({"variant": variant, "seed": seed, "outcome": "completed",
                          "sim_time_s": 60.0 + seed, "wall_time_s": 3.0 + 0.1 * seed,
                          "final_position_error_m": 0.01 * (k + 1) + 0.001 * seed,
                          "link_motor_calls": 4000 + seed, "link_motor_nacks": 10,
                          "fault_undetected": k * seed,
                          "e_max_syst_mm": 40.0 * (k + 1) + seed, "r_cw_mm": 20.0 + seed,
                          "r_ccw_mm": 30.0 + k})
    store.consolidate()
    return out


def test_default_plot_shows_the_specs_own_columns_first_and_no_constant(tmp_path: Path) -> None:
    from emulator.campaign.report import plot_metrics, summarize
    from emulator.campaign.store import read_results

    shown, left_out = plot_metrics(summarize(read_results(_sweep(tmp_path), COLUMNS)))
    assert shown == ["e_max_syst_mm", "r_cw_mm", "r_ccw_mm", "fault_undetected",
                     "final_position_error_m", "link_motor_calls", "sim_time_s", "wall_time_s"]
    assert left_out == ["link_motor_nacks"]  # 10 in every run: a flat box


def test_default_plot_stops_at_eleven_panels() -> None:
    from collections import Counter

    from emulator.campaign.report import VariantSummary, plot_metrics

    s = VariantSummary("v", 2, Counter(completed=2))
    for i in range(14):
        s.metrics[f"link_motor_c{i}"] = {}
        s.values[f"link_motor_c{i}"] = [0.0, float(i + 1)]
    shown, left_out = plot_metrics([s])
    assert len(shown) == 11 and left_out == ["link_motor_c11", "link_motor_c12", "link_motor_c13"]


def test_metric_flags_choose_the_panels_and_a_wrong_one_is_one_line(tmp_path: Path) -> None:
    out, png = _sweep(tmp_path), tmp_path / "s.png"
    r = CliRunner().invoke(main, ["campaign", "report", str(out), "--plot", str(png),
                                  "--metric", "r_ccw_mm", "--metric", "link_motor_nacks"])
    assert r.exit_code == 0, r.output
    assert f"plot: {png}: outcomes, r_ccw_mm, link_motor_nacks" in r.output
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = CliRunner().invoke(main, ["campaign", "report", str(out), "--plot", str(png),
                                  "--metric", "e_max_syst"])
    assert r.exit_code == 2
    assert "no values of e_max_syst in these results; metrics with values: " in r.output
    assert "Traceback" not in r.output
    r = CliRunner().invoke(main, ["campaign", "report", str(out), "--metric", "r_cw_mm"])
    assert r.exit_code == 2 and "give --plot too" in r.output
