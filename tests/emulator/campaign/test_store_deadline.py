from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from emulator.campaign import deadline
from emulator.campaign.columns import fault_values
from emulator.campaign.deadline import RunTimeout, call_with_limit
from emulator.campaign.jobs import COLUMNS
from emulator.campaign.store import ResultStore, parts_dir, read_results


def _row(variant: str, seed: int, outcome: str = "completed", **kw: object) -> dict:
    return {"variant": variant, "seed": seed, "outcome": outcome, "variant_digest": "d", **kw}


def test_rows_are_parts_until_merged_then_one_file(tmp_path: Path) -> None:
    out = tmp_path / "r.parquet"
    store = ResultStore(out, COLUMNS)
    store.append(_row("b", 1, final_position_error_m=0.5))
    store.append(_row("a", 2, "timeout", reason="over its limit"))
    # readable while running: parts only, no file yet
    assert not out.exists()
    assert read_results(out, COLUMNS).num_rows == 2
    assert set(store.done()) == {("b", 1), ("a", 2)}
    assert store.consolidate([("a", 2), ("b", 1)]) == 2
    assert not parts_dir(out).exists()
    t = pq.read_table(out)
    assert t.column("variant").to_pylist() == ["a", "b"]
    assert t.column("final_position_error_m").to_pylist() == [None, 0.5]
    assert t.schema.field("seed").type == pa.int64()


def test_later_row_of_a_run_wins_and_old_files_gain_new_columns(tmp_path: Path) -> None:
    out = tmp_path / "r.parquet"
    # a file from an older version: fewer columns
    pq.write_table(pa.Table.from_pylist([_row("a", 1, "error", reason="boom")]), out)
    store = ResultStore(out, COLUMNS)
    store.append(_row("a", 1, final_position_error_m=0.1))
    t = read_results(out, COLUMNS)
    assert t.num_rows == 1 and t.column("outcome").to_pylist() == ["completed"]
    assert "fault_corruptions" in t.column_names
    store.consolidate()
    assert pq.read_table(out).column("outcome").to_pylist() == ["completed"]


def test_undeclared_column_is_refused(tmp_path: Path) -> None:
    with pytest.raises(KeyError, match="undeclared"):
        ResultStore(tmp_path / "r.parquet", COLUMNS).append(_row("a", 1, speed=3))


def test_fault_counters_count_the_fault_log() -> None:
    log = [{"kind": "corrupt:armed"},
           {"kind": "corrupt", "direction": "response", "undetected": True, "wrong_data": True,
            "host_rejected": False},
           {"kind": "corrupt", "direction": "response", "undetected": True, "wrong_data": True,
            "host_rejected": True},
           {"kind": "corrupt", "direction": "request", "undetected": True, "wrong_command": True},
           {"kind": "corrupt", "direction": "response", "undetected": False, "wrong_data": False},
           {"kind": "reset_module"}, {"kind": "nack"}]
    v = fault_values(log)
    assert v == {"fault_corruptions": 4, "fault_corrupt_requests": 1,
                 "fault_corrupt_responses": 3, "fault_undetected": 3, "fault_wrong_commands": 1,
                 "fault_wrong_data": 2, "fault_wrong_data_used": 1, "fault_nacks": 1,
                 "fault_reboots": 1}


@pytest.mark.timeout(60)  # a hang guard: the limit below is what the test is about
def test_call_with_limit_interrupts_a_python_loop() -> None:
    with pytest.raises(RunTimeout):
        call_with_limit(lambda: [None for _ in iter(int, 1)], 0.2)  # never ends by itself


class _Timers:
    """Every timer ``call_with_limit`` starts, kept so the test can look at them."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.started: list[threading.Timer] = []
        real = threading.Timer

        def timer(interval: float, function: Callable[[], None]) -> threading.Timer:
            t = real(interval, function)
            self.started.append(t)
            return t

        monkeypatch.setattr(deadline.threading, "Timer", timer)


@pytest.mark.timeout(60)
def test_call_with_limit_passes_results_and_errors_and_leaves_nothing_behind(
        monkeypatch: pytest.MonkeyPatch) -> None:
    timers = _Timers(monkeypatch)
    # limits far beyond what the calls take, on any machine: only a hang reaches them
    assert call_with_limit(lambda: 42, 600.0) == 42

    def boom() -> None:
        raise ValueError("boom")

    with pytest.raises(ValueError, match="boom"):
        call_with_limit(boom, 600.0)
    assert len(timers.started) == 2
    for timer in timers.started:
        timer.join()  # cancelled: its thread ends at once, without waiting for the limit
        assert timer.finished.is_set() and not timer.is_alive()
        # a timer that fires just as the call returns finds it done: nothing lands here
        timer.function()
