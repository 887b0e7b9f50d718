from __future__ import annotations

from pathlib import Path

import pytest

from host.motion.script import (
    Backward,
    BackwardArc,
    Brake,
    DelayMs,
    Forward,
    ForwardArc,
    Left,
    Right,
    ScriptError,
    Stop,
    load_script,
    parse_command,
    parse_script,
)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("FORWARD(900, 100)", Forward(900.0, 100.0)),
        ("BACKWARD(680,50)", Backward(680.0, 50.0)),
        ("LEFT(90, 100)", Left(90.0, 100.0)),
        ("RIGHT(45.5, 50)", Right(45.5, 50.0)),
        ("FORWARD_ARC(0, 500, 90, 100)", ForwardArc(0, 500.0, 90.0, 100.0)),
        ("BACKWARD_ARC(1, 300, 180, 80)", BackwardArc(1, 300.0, 180.0, 80.0)),
        ("DELAY_MS(500)", DelayMs(500.0)),
        ("DELAY_MS(0)", DelayMs(0.0)),
        ("STOP()", Stop()),
        ("BRAKE( )", Brake()),
        ("forward(10, 10);", Forward(10.0, 10.0)),
    ],
)
def test_good_commands(text: str, expected: object) -> None:
    assert parse_command(text) == expected


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("JUMP(1)", "unknown command 'JUMP'"),
        ("FORWARD(900)", "takes 2 argument(s), got 1"),
        ("FORWARD(900, 100, 1)", "takes 2 argument(s), got 3"),
        ("FORWARD(abc, 100)", "dist must be a number"),
        ("FORWARD(-5, 100)", "dist = -5 mm is out of range"),
        ("FORWARD(0, 100)", "dist = 0 mm is out of range"),
        ("FORWARD(100, 0)", "speed = 0 mm/s is out of range"),
        ("FORWARD(100, 1001)", "speed = 1001 mm/s is out of range"),
        ("FORWARD(100, nan)", "speed must be finite"),
        ("LEFT(0, 100)", "angle = 0 deg is out of range"),
        ("FORWARD_ARC(2, 500, 90, 100)", "dir must be 0 (left) or 1 (right)"),
        ("FORWARD_ARC(0, 0, 90, 100)", "radius = 0 mm is out of range"),
        ("FORWARD_ARC(0, 130, 90, 900)", "outer wheel would need"),
        ("DELAY_MS(-1)", "time = -1 ms is out of range"),
        ("STOP(1)", "takes 0 argument(s), got 1"),
        ("FORWARD 900 100", "expected NAME(arguments)"),
    ],
)
def test_bad_commands(text: str, reason: str) -> None:
    with pytest.raises(ValueError, match=None) as err:
        parse_command(text)
    assert reason in str(err.value)


def test_script_with_comments_and_blank_lines() -> None:
    text = "# square leg\n\nFORWARD(900, 100)  # go\n   \nLEFT(90, 100)\n"
    lines = parse_script(text, "leg.txt")
    assert [(s.line, s.command) for s in lines] == [(3, Forward(900.0, 100.0)), (5, Left(90.0, 100.0))]


@pytest.mark.parametrize(
    ("text", "line", "reason"),
    [
        ("FORWARD(900, 100)\nLEFT(90)\n", 2, "takes 2 argument(s)"),
        ("# only comments\n\n", 1, "no commands"),
        ("STOP()\nSTOP()\nWAIT(3)\n", 3, "unknown command"),
    ],
)
def test_bad_script_names_file_and_line(text: str, line: int, reason: str) -> None:
    with pytest.raises(ScriptError) as err:
        parse_script(text, "s.txt")
    assert (err.value.file, err.value.line) == ("s.txt", line)
    assert reason in err.value.reason
    assert str(err.value).startswith(f"s.txt:{line}: ")


def test_load_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ScriptError, match="cannot read script"):
        load_script(tmp_path / "nope.txt")


def test_packaged_square_script_parses() -> None:
    square = Path(__file__).resolve().parents[2] / "host" / "scripts" / "square.txt"
    cmds = [s.command for s in load_script(square)]
    assert cmds.count(Forward(900.0, 100.0)) == 4
    assert cmds.count(Left(90.0, 100.0)) == 4
