"""Whole campaigns: a real LocalCluster, a real `dask scheduler` + `dask worker`, kill + resume."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner

from emulator.campaign import jobs as jobs_mod
from emulator.campaign import run_campaign, spec_from_dict
from emulator.campaign.store import parts_dir
from emulator.cli import main
from emulator.experiments.run import run_job

REPO = Path(__file__).resolve().parents[3]
BIN = Path(sys.executable).parent
CORRUPT = "corrupt:address=0x11,direction=response,rate=0.05"


def _campaign(*args: str) -> object:
    r = CliRunner().invoke(main, ["campaign", *args])
    assert r.exit_code == 0, r.output
    return r


@pytest.mark.timeout(240)
def test_local_cluster_campaign_writes_one_row_per_run_and_skips_them_next_time(
        tmp_path: Path, make_spec: Callable[..., Path], leg: Path) -> None:
    spec = make_spec(f'seeds = [3]\nscript = "leg.txt"\n[[variant]]\nname = "clean"\n'
                     f'[[variant]]\nname = "corrupt"\nfaults = ["{CORRUPT}"]\n')
    out = tmp_path / "r.parquet"
    r = _campaign(str(spec), "--out", str(out), "--workers", "2")
    assert "2 runs made (2 completed)" in r.output  # type: ignore[attr-defined]
    t = pq.read_table(out)
    rows = {row["variant"]: row for row in t.to_pylist()}
    assert set(rows) == {"clean", "corrupt"} and t.num_rows == 2
    clean, corrupt = rows["clean"], rows["corrupt"]
    assert clean["seed"] == corrupt["seed"] == 3
    assert clean["outcome"] == "completed" and clean["reason"] is None
    assert clean["fault_corruptions"] == 0 and corrupt["fault_corruptions"] > 0
    assert corrupt["link_sensor_rereads"] > 0 and clean["link_sensor_rereads"] == 0
    assert corrupt["fault_corrupt_responses"] == corrupt["fault_corruptions"]
    assert clean["wall_time_s"] > 0 and clean["link_motor_calls"] > 0
    # the same run as `robot-emu run --seed 3 --script leg.txt`: deterministic
    report, _ = run_job(seed=3, script=leg)
    assert clean["final_position_error_m"] == report["error"]["position_m"]
    assert clean["window_heading_error_deg"] == report["goal"]["heading_deg"]
    assert clean["sim_time_s"] == report["sim_time_s"]
    # re-running the command finds every run done: nothing runs, nothing changes
    r = _campaign(str(spec), "--out", str(out))
    assert "0 runs made" in r.output and "2 already done" in r.output  # type: ignore[attr-defined]
    assert pq.read_table(out).equals(t)


def _stop(p: subprocess.Popen[bytes]) -> None:
    if p.poll() is None:
        p.terminate()
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def _scheduler_address(path: Path, scheduler: subprocess.Popen[bytes], log: Path) -> str:
    """The address the scheduler wrote to its --scheduler-file, once it has (its own port
    0: no port picked here and released for it to take)."""
    while True:
        try:
            return str(json.loads(path.read_text())["address"])
        except (OSError, ValueError, KeyError):  # not written yet, or half
            if scheduler.poll() is not None:
                pytest.fail(f"dask scheduler exited {scheduler.returncode}:\n{log.read_text()}")
            time.sleep(0.05)


@pytest.fixture
def dask_cluster(tmp_path: Path) -> Iterator[str]:
    """A `dask scheduler` and one `dask worker` on 127.0.0.1, as the user would start them."""
    sched_file = tmp_path / "scheduler.json"
    log_path = tmp_path / "dask.log"
    log = open(log_path, "wb")  # noqa: SIM115
    common = {"cwd": REPO, "stdout": log, "stderr": subprocess.STDOUT}
    scheduler = subprocess.Popen([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1",
                                  "--port", "0", "--scheduler-file", str(sched_file),
                                  "--no-dashboard"], **common)
    worker = None
    try:
        address = _scheduler_address(sched_file, scheduler, log_path)
        worker = subprocess.Popen([str(BIN / "dask"), "worker", address, "--nthreads", "1",
                                   "--nworkers", "1", "--no-dashboard", "--host", "127.0.0.1"],
                                  **common)
        from distributed import Client

        with Client(address, timeout="60s") as c:
            c.wait_for_workers(1)  # the test's timeout guards a worker that never comes
        yield address
    finally:
        if worker is not None:
            _stop(worker)
        _stop(scheduler)
        log.close()


@pytest.mark.timeout(240)
def test_campaign_on_an_existing_dask_scheduler(tmp_path: Path, make_spec: Callable[..., Path],
                                                dask_cluster: str) -> None:
    spec = make_spec('seeds = [0, 1]\nscript = "leg.txt"\n')
    out = tmp_path / "r.parquet"
    r = _campaign(str(spec), "--out", str(out), "--scheduler", dask_cluster)
    assert "2 runs made (2 completed)" in r.output  # type: ignore[attr-defined]
    t = pq.read_table(out)
    assert sorted(t.column("seed").to_pylist()) == [0, 1]
    assert set(t.column("outcome").to_pylist()) == {"completed"}
    assert t.column("variant").to_pylist() == ["default", "default"]


HOLD = Path(__file__).with_name("hold")  # its sitecustomize holds the runs not let through


def _start(spec: Path, out: Path, *extra: str, run_seeds: str,
           release: Path | None = None) -> subprocess.Popen[str]:
    """The campaign command in its own process group; only the runs of ``run_seeds`` go
    (hold/sitecustomize.py), the others wait for the file ``release`` (forever if None)."""
    env = {**os.environ, "ROBOT_FIL_TEST_RUN_SEEDS": run_seeds,
           "ROBOT_FIL_TEST_RELEASE": str(release or ""),
           "PYTHONPATH": os.pathsep.join([str(HOLD), str(REPO), os.environ.get("PYTHONPATH", "")])}
    return subprocess.Popen([str(BIN / "robot-emu"), "campaign", str(spec), "--out", str(out),
                             "--workers", "1", *extra], cwd=REPO, text=True, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, preexec_fn=_ctrl_c_as_in_a_terminal)


def _ctrl_c_as_in_a_terminal() -> None:
    """SIGINT back to its default in the child, so that Python makes it KeyboardInterrupt: a
    suite started in the background by a shell without job control (a CI runner) inherits
    SIGINT ignored, and Python leaves an ignored SIGINT ignored."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _wait_parts(out: Path, n: int, p: subprocess.Popen[str]) -> None:
    """Until ``n`` rows are written as parts; the process must still be running (its other
    runs are held), the test's timeout guards a hang."""
    while len(list(parts_dir(out).glob("*.parquet"))) < n:
        if p.poll() is not None:
            out_text, err_text = p.communicate()
            pytest.fail(f"the campaign ended (exit {p.returncode}) with fewer than {n} rows "
                        f"written:\nstdout:\n{out_text}\nstderr:\n{err_text}")
        time.sleep(0.05)


@pytest.mark.timeout(400)
def test_interrupted_and_killed_campaign_resumes_losing_nothing(
        tmp_path: Path, make_spec: Callable[..., Path]) -> None:
    spec = make_spec('seeds = [0, 1, 2, 3]\nscript = "leg.txt"\n')
    out = tmp_path / "r.parquet"
    # Ctrl-C after the first run (seed 0; the next is held): its row is merged into the
    # file, exit 130. Once the rows are merged (the parts are gone) the held run is let go:
    # the engine may wait for a running task before it closes
    release = tmp_path / "release"
    p = _start(spec, out, run_seeds="0", release=release)
    try:
        _wait_parts(out, 1, p)
        p.send_signal(signal.SIGINT)
        while parts_dir(out).exists() and p.poll() is None:
            time.sleep(0.05)
        release.touch()
        _, err = p.communicate()  # the test's timeout guards a hang
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.communicate()
    assert p.returncode == 130, err
    assert "interrupted" in err and "resume" in err, err
    first = pq.read_table(out).to_pylist()
    assert [r["seed"] for r in first] == [0] and not parts_dir(out).exists()
    # killed outright (SIGKILL, the whole process group) after one more run (seed 1; the
    # others are held, so the group is alive): the part it wrote survives
    p = _start(spec, out, "--engine", "processes", run_seeds="1")
    try:
        _wait_parts(out, 1, p)
    finally:
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
    assert len(list(parts_dir(out).glob("*.parquet"))) == 1
    # the same command again: resumes, runs only the rest (2 and 3)
    r = _campaign(str(spec), "--out", str(out), "--engine", "processes")
    assert "2 runs made" in r.output, r.output  # type: ignore[attr-defined]
    t = pq.read_table(out)
    assert t.column("seed").to_pylist() == [0, 1, 2, 3]  # in spec order, each once
    assert set(t.column("outcome").to_pylist()) == {"completed"}
    by_seed = {row["seed"]: row for row in t.to_pylist()}
    assert by_seed[0] == first[0]  # the row written before the interruption is kept as it was
    assert not parts_dir(out).exists()


@pytest.mark.timeout(120)
def test_timeout_error_and_aborted_runs_are_rows(tmp_path: Path, leg: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "r.parquet"
    # ten minutes of robot time: no build finishes it in the 0.3 s the run is given
    (tmp_path / "long.txt").write_text("FORWARD(500, 50)\nBACKWARD(500, 50)\n" * 30 + "STOP()\n")
    spec = spec_from_dict({
        "seeds": [0], "script": "long.txt", "run_timeout_s": 0.3,
        "variant": [{"name": "slow"}],
    }, base_dir=tmp_path)
    with ThreadPoolExecutor(2) as ex:
        s = run_campaign(spec, out, ex)
    row = pq.read_table(out).to_pylist()[0]
    assert (row["outcome"], s.outcomes["timeout"]) == ("timeout", 1)
    assert "0.3 s" in row["reason"] and row["wall_time_s"] >= 0.3  # the limit ran out, then the row

    # a host that gives up (no module answers) is aborted; a run that raises is an error
    real = jobs_mod._run

    def flaky(job: jobs_mod.RunJob) -> dict:
        if job.variant == "broken":
            raise RuntimeError("model blew up\nsecond line")
        return real(job)

    monkeypatch.setattr(jobs_mod, "_run", flaky)
    out2 = tmp_path / "r2.parquet"
    spec = spec_from_dict({
        "seeds": [0], "script": "leg.txt",
        "variant": [{"name": "broken"}, {"name": "no sensor", "faults": ["nack:address=0x11"]}],
    }, base_dir=tmp_path)
    with ThreadPoolExecutor(2) as ex:
        s = run_campaign(spec, out2, ex)
    rows = {r["variant"]: r for r in pq.read_table(out2).to_pylist()}
    assert rows["broken"]["outcome"] == "error"
    assert rows["broken"]["reason"] == "RuntimeError: model blew up"
    assert rows["no sensor"]["outcome"] == "aborted" and "0x11" in rows["no sensor"]["reason"]
    # --retry-failed runs the error row again, not the aborted one
    monkeypatch.setattr(jobs_mod, "_run", real)
    from emulator.campaign.runner import pending_jobs
    from emulator.campaign.store import ResultStore

    pending, skipped = pending_jobs(spec, ResultStore(out2, jobs_mod.COLUMNS), retry_failed=True)
    assert [j.variant for j in pending] == ["broken"] and skipped == 1


@pytest.mark.timeout(60)
def test_changed_variant_is_refused_on_resume(tmp_path: Path, make_spec: Callable[..., Path]) -> None:
    out = tmp_path / "r.parquet"
    spec = make_spec('seeds = [0]\nscript = "leg.txt"\n[[variant]]\nname = "a"\n')
    from emulator.campaign.store import ResultStore

    ResultStore(out, jobs_mod.COLUMNS).append(
        {"variant": "a", "seed": 0, "outcome": "completed", "variant_digest": "0ther"})
    r = CliRunner().invoke(main, ["campaign", str(spec), "--out", str(out)])
    assert r.exit_code == 1 and "different definition" in r.output
    assert len(r.output.strip().splitlines()) == 1


@pytest.mark.timeout(120)
def test_experiment_row_has_its_figures_with_the_variants_faults(tmp_path: Path) -> None:
    from emulator.experiments.rotation import rotate
    from emulator.scenario import load_scenario

    spec = spec_from_dict({"seeds": [2], "experiment": {"name": "rotate", "angle_deg": 20, "n": 1},
                           "variant": [{"name": "c", "faults": [CORRUPT]}]}, base_dir=tmp_path)
    row = jobs_mod.run_one(spec.jobs()[0])
    assert row["outcome"] == "completed", row
    faulted = dataclasses.replace(load_scenario(None), faults=[
        ("corrupt", {"address": 0x11, "direction": "response", "rate": 0.05})])
    ref = rotate(20.0, 1, seed=2, scenario=faulted)
    assert row["mean_final_error_deg"] == ref.runs[0].final_error_deg
    assert row["final_heading_error_deg"] is not None and row.get("ex_mm") is None
    # the procedure's robot counts as a script run's does (test_experiment_counters.py)
    assert row["fault_corruptions"] > 0 and row["link_sensor_rereads"] > 0
