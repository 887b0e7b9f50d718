"""The search on a model of a run (no robot): budget, shrink, determinism, runs ahead."""

from concurrent.futures import ThreadPoolExecutor

import pytest

from emulator.explore.prop import Property, PropertyError
from emulator.explore.runs import Runs
from emulator.explore.search import SearchConfig, search

CALLS: list[list] = []


def model_run(job):
    """A robot whose motor link resends once per corrupted request to 0x10 that can hit
    (rate > 0 inside the 30 s run), and that raises on a nack of the battery ADC."""
    CALLS.append(job.faults)
    resends = sum(1 for kind, p in job.faults
                  if kind == "corrupt" and p["address"] == 0x10
                  and p["direction"] == "request" and p["rate"] > 0)
    if any(kind == "nack" and p["address"] == 0x48 for kind, p in job.faults):
        return {"outcome": "error", "reason": "RuntimeError: the model broke"}
    return {"outcome": "completed", "reason": None, "sim_time_s": 30.0, "script": "x",
            "link": {"motor": {"resends": resends}}}


class Job:
    def __init__(self, faults):
        self.faults = faults


def explore(prop, budget, seed=1, kinds=("corrupt",), executor=None):
    CALLS.clear()
    runs = Runs(Job, "leg.txt", executor, window=4 if executor else 0, run=model_run)
    return search(Property.parse(prop), runs,
                  SearchConfig(budget=budget, seed=seed, kinds=list(kinds), max_faults=3))


def test_a_violation_is_shrunk_to_the_smallest_schedule():
    found = explore("link.motor.resends == 0", budget=60)
    assert found.minimal == [("corrupt", {"address": 0x10, "direction": "request", "rate": 0.001,
                                          "bits": 1, "start_s": 0.0, "end_s": 0.0})]
    assert found.verdict.names == {"link.motor.resends": 1}
    p = found.progress
    assert p.found_at is not None and p.shrink_steps >= 1
    assert p.tried == len(CALLS) <= 60  # each schedule run once, the baseline first
    assert CALLS[0] == []


def test_no_violation_tries_the_whole_budget():
    found = explore("link.motor.resends >= 0", budget=25)
    assert found.minimal is None and found.budget_spent
    assert found.progress.tried == len(CALLS) == 25
    assert found.span_s == (0.0, 30.0)


@pytest.mark.parametrize("budget", [3, 8, 15])
def test_the_budget_bounds_the_shrink_too(budget):
    found = explore("link.motor.resends == 0", budget=budget, seed=4)
    assert len(CALLS) == found.progress.tried <= budget
    if found.minimal is not None:  # the smallest failing schedule seen within the budget
        assert model_run(Job(found.minimal))["link"]["motor"]["resends"] > 0


def test_the_same_seed_gives_the_same_search():
    a = explore("link.motor.resends == 0", budget=40, seed=7)
    calls_a = list(CALLS)
    b = explore("link.motor.resends == 0", budget=40, seed=7)
    assert (a.minimal, a.progress, a.first_failing) == (b.minimal, b.progress, b.first_failing)
    assert calls_a == CALLS


def test_runs_ahead_on_an_engine_change_nothing():
    serial = explore("link.motor.resends == 0", budget=40, seed=3)
    with ThreadPoolExecutor(2) as pool:
        ahead = explore("link.motor.resends == 0", budget=40, seed=3, executor=pool)
    assert (ahead.minimal, ahead.progress) == (serial.minimal, serial.progress)
    quiet = explore("link.motor.resends >= 0", budget=20, seed=3)
    with ThreadPoolExecutor(2) as pool:
        quiet_ahead = explore("link.motor.resends >= 0", budget=20, seed=3, executor=pool)
    assert quiet_ahead.progress == quiet.progress


def test_a_run_that_raises_breaks_any_property():
    found = explore("outcome == 'completed' or reason is not None", budget=60, kinds=("nack",))
    assert found.minimal == [("nack", {"address": 0x48, "start_s": 0.0, "duration_s": 0.0})]
    assert found.verdict.names["outcome"] == "error"


def test_a_property_that_fails_without_faults_is_the_empty_schedule():
    found = explore("link.motor.resends > 0", budget=10)
    assert found.minimal == [] and found.progress.tried == 1 and found.notes


def test_an_unknown_name_stops_at_the_first_result():
    with pytest.raises(PropertyError, match="no 'link.sensor'"):
        explore("link.sensor.resends == 0", budget=10)
    assert len(CALLS) == 1


def test_the_search_does_not_depend_on_what_else_is_imported(tmp_path, monkeypatch):
    # Hypothesis mixes constants of the local modules imported so far into its draws
    before = explore("link.motor.resends == 0", budget=60, seed=1)
    runs_before = list(CALLS)
    (tmp_path / "lots_of_constants.py").write_text(
        f"NUMBERS = {list(range(1, 1000, 3))}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    __import__("lots_of_constants")
    after = explore("link.motor.resends == 0", budget=60, seed=1)
    assert CALLS == runs_before  # the same schedules, in the same order
    assert (after.minimal, after.progress) == (before.minimal, before.progress)
