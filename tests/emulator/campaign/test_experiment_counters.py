"""An experiment's row counts what the host links and the fault logs of all its robots counted,
and the simulated time they spent."""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from emulator.campaign import jobs as jobs_mod
from emulator.campaign import spec_from_dict
from emulator.campaign.columns import FAULTS, LINK
from emulator.experiments import procedures
from emulator.experiments.rig import RIG_OBSERVERS

# sensor answers corrupted, a short NACK window and a reboot of the sensor module, in each
# of drift's two robots (1 s at rest each, after the calibration)
MIX = ["corrupt:address=0x11,rate=0.05", "nack:address=0x11,start_s=1.5,duration_s=0.02",
       "reset_module:module=sensor,at_s=1.6"]
DRIFT = {"name": "drift", "t_s": 1, "n": 2}


def _jobs(tmp_path: Path) -> dict[str, Any]:
    spec = spec_from_dict({"seeds": [4], "experiment": DRIFT,
                           "variant": [{"name": "mix", "faults": MIX}, {"name": "clean"}]},
                          base_dir=tmp_path)
    return {job.variant: job for job in spec.jobs()}


@pytest.fixture
def built_rigs() -> Iterator[list[Any]]:
    rigs: list[Any] = []
    RIG_OBSERVERS.append(rigs.append)
    yield rigs
    RIG_OBSERVERS.remove(rigs.append)


@pytest.mark.timeout(120)
def test_a_faulted_experiment_row_sums_the_counters_of_its_robots(
        tmp_path: Path, built_rigs: list[Any]) -> None:
    job = _jobs(tmp_path)["mix"]
    row = jobs_mod.run_one(job)
    assert row["outcome"] == "completed", row
    # the same experiment again, by hand, with the variant's faults: its robots' own counts
    procedures.drift(t_s=1, n=2, seed=4, scenario=dataclasses.replace(job.scenario, faults=job.faults))
    rigs = built_rigs[-2:]
    assert len(built_rigs) == 4  # run_one's two robots, then these two

    def total(fn: Any) -> int:
        return sum(fn(rig) for rig in rigs)

    def link(rig: Any, module: str) -> Any:
        return (rig.robot.motor if module == "motor" else rig.robot.sensors).client.stats

    def logged(kind: str) -> int:
        return total(lambda rig: sum(1 for r in rig.emu.faults.log if r.kind == kind))

    for m in ("motor", "sensor"):
        for c in ("calls", "ok", "rereads", "nacks", "resends", "discoveries"):
            assert row[f"link_{m}_{c}"] == total(lambda rig, m=m, c=c: getattr(link(rig, m), c)), (m, c)
        assert row[f"link_{m}_version"] == 1  # the version both robots' modules speak, not a sum
    assert row["link_sensor_reboots_recovered"] == total(lambda rig: rig.robot.sensors.reboots) == 2
    assert row["fault_corruptions"] == logged("corrupt") > 0
    assert row["fault_nacks"] == logged("nack") > 0
    assert row["fault_reboots"] == logged("reset_module") == 2  # one in each robot
    # a sum over both robots, not the last one's
    assert row["link_sensor_rereads"] > link(rigs[-1], "sensor").rereads > 0
    # the simulated time too: each robot's own clock, the same for the seed as by hand
    assert row["sim_time_s"] == round(total(lambda rig: rig.emu.clock.now()), 6)
    assert row["sim_time_s"] > rigs[-1].emu.clock.now() + DRIFT["t_s"]
    assert row["link_sensor_rereads"] == row["fault_corrupt_responses"]  # each corruption re-read


@pytest.mark.timeout(120)
def test_an_experiment_row_without_faults_has_zero_fault_counters_not_nulls(tmp_path: Path) -> None:
    row = jobs_mod.run_one(_jobs(tmp_path)["clean"])
    assert row["outcome"] == "completed", row
    assert row["mean_abs_dpsi_deg"] is not None
    assert {c.name: row[c.name] for c in FAULTS} == {c.name: 0 for c in FAULTS}
    assert all(row[c.name] is not None for c in LINK)
    assert row["link_sensor_calls"] > 0 and row["link_motor_calls"] > 0
    assert row["link_sensor_rereads"] == row["link_sensor_resends"] == 0
    # two robots, each started, calibrated and then at rest for t_s
    assert row["sim_time_s"] > DRIFT["n"] * DRIFT["t_s"]
    assert jobs_mod.run_one(_jobs(tmp_path)["clean"])["sim_time_s"] == row["sim_time_s"]


def test_an_experiment_counts_only_the_robots_its_own_thread_builds() -> None:
    # a worker of an existing Dask cluster may run other jobs in its other threads
    def announce(rig: str) -> None:
        for observe in list(RIG_OBSERVERS):
            observe(rig)

    before = list(RIG_OBSERVERS)
    with jobs_mod.rigs_built() as rigs:
        other = threading.Thread(target=announce, args=("another job's robot",))
        other.start()
        other.join()
        announce("this job's robot")
    assert rigs == ["this job's robot"]
    assert RIG_OBSERVERS == before
