"""host.served_clock.ServedRobotClock: a program under `robot-emu exec` keeps the robot's own time."""

from __future__ import annotations

import pytest

from emulator.clock import VirtualClock
from emulator.control import ENV_SOCKET, Controller, ControlServer
from emulator.devnode.pacing import Pacer
from host.served_clock import ENV_CONTROL_SOCKET, ServedRobotClock, ServedRobotClockError
from tests.emulator.test_control import FakeWall


@pytest.fixture
def served():
    clock, wall = VirtualClock(), FakeWall()  # stands still unless the test moves it
    pacer = Pacer(clock, wall=wall, max_catch_up_s=10.0)
    with ControlServer(Controller(None, clock, pacer=pacer)) as srv:
        yield srv, clock, pacer, wall


def test_the_host_names_the_emulators_control_variable() -> None:
    assert ENV_CONTROL_SOCKET == ENV_SOCKET


def test_sleep_advances_the_paused_robot_exactly_and_close_resumes_pacing(served) -> None:
    srv, clock, pacer, wall = served
    fired: list[int] = []
    clock.schedule_in(0.010, lambda: fired.append(clock.now_ns()))
    with ServedRobotClock(str(srv.path)) as robot:
        assert pacer.paused
        assert robot.now() == 0.0
        robot.sleep(0.0105)
        assert robot.now() == pytest.approx(0.0105) and fired == [10_000_000]
        robot.sleep(0)  # nothing to advance
        wall.t += 3.0  # the machine's time does not move the robot's
        pacer.sync()
        assert clock.now_ns() == 10_500_000
    assert not pacer.paused
    wall.t += 0.5
    pacer.sync()
    assert clock.now_ns() == 510_500_000  # from where the clock left it, not a jump


def test_a_robot_paused_before_stays_paused(served) -> None:
    srv, _, pacer, _ = served
    pacer.pause()
    ServedRobotClock(str(srv.path)).close()
    assert pacer.paused


def test_the_environment_names_the_socket(served, monkeypatch) -> None:
    srv, _, pacer, _ = served
    monkeypatch.setenv(ENV_CONTROL_SOCKET, str(srv.path))
    with ServedRobotClock():
        assert pacer.paused


@pytest.mark.parametrize(("path", "message"), [
    (None, "ROBOT_EMU_CONTROL is not set"),
    ("/nonexistent/robot.sock", "cannot reach the served robot at /nonexistent/robot.sock"),
])
def test_no_served_robot_is_a_clear_error(monkeypatch, path, message) -> None:
    monkeypatch.delenv(ENV_CONTROL_SOCKET, raising=False)
    with pytest.raises(ServedRobotClockError, match=message):
        ServedRobotClock(path)


def test_a_robot_that_is_not_paced_says_so() -> None:
    clock = VirtualClock()
    with ControlServer(Controller(None, clock)) as srv, \
            pytest.raises(ServedRobotClockError, match="not paced"):
        ServedRobotClock(str(srv.path))
