"""The default square script against the emulated robot; the thesis's accuracy goal."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from host.motion import load_script
from tests.host.emu_helpers import TruthRecorder, make_emulator, make_robot

SQUARE = Path(__file__).resolve().parents[2] / "host" / "scripts" / "square.txt"
GOAL_HEADING_DEG = 10.0
GOAL_POSITION_M = 0.1


@pytest.mark.parametrize("method", ["thesis", "fusion"])
def test_square_meets_thesis_goal(method: str) -> None:
    emu = make_emulator(seed=1)
    robot = make_robot(emu)
    idents = robot.start()
    assert set(idents) == {"motor", "sensor"}
    robot.calibrate(1000)
    rec = TruthRecorder(emu)
    script = load_script(SQUARE)
    robot.run(script, method=method, on_tick=rec)
    assert robot.executor is not None
    assert robot.executor.stats.commands == len(script)
    heading_err_deg, position_err_m = rec.window_errors(10.0)
    assert heading_err_deg < GOAL_HEADING_DEG
    assert position_err_m < GOAL_POSITION_M
    # the robot really drove a square: it went about 0.9 m out and came back near its start
    xs = [s.truth[0] for s in rec.samples]
    assert max(xs) - min(xs) == pytest.approx(0.9, abs=0.1)
    x0, y0, _ = rec.samples[0].truth
    x1, y1, _ = rec.samples[-1].truth
    assert math.hypot(x1 - x0, y1 - y0) < 0.2
