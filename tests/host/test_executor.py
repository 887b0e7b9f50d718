from __future__ import annotations

import math

import pytest

from host.localization import PoseEstimator, PoseMethod
from host.motion import Executor, MissionAborted, MotionConfig, MotionError, TickRecord
from host.motion.script import (
    Backward,
    Brake,
    DelayMs,
    Forward,
    ForwardArc,
    Left,
    Right,
    Stop,
    parse_script,
)
from host.motion.supervision import SupervisionConfig
from tests.host.fakes import FakeRobot


def _executor(robot: FakeRobot, method: str = "thesis", **cfg: float) -> Executor:
    return Executor(robot, robot, robot, PoseEstimator(method), config=MotionConfig(**cfg))  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("cmd", "sign"),
    [(Forward(500.0, 100.0), 1.0), (Backward(300.0, 200.0), -1.0), (Forward(50.0, 20.0), 1.0)],
)
def test_straight_stops_at_target(cmd: Forward | Backward, sign: float) -> None:
    robot = FakeRobot()
    ex = _executor(robot)
    ex.run([cmd])
    assert robot.x_mm == pytest.approx(sign * cmd.dist_mm, abs=5.0)
    assert ex.pose.x_mm == pytest.approx(robot.x_mm, abs=1.0)
    assert max(abs(v) for v in robot.v) < 1.0  # settled


def test_acceleration_is_limited() -> None:
    robot = FakeRobot()
    seen: list[TickRecord] = []
    ex = Executor(robot, robot, robot, config=MotionConfig(accel_mm_s2=200.0), on_tick=seen.append)
    ex.run([Forward(800.0, 300.0)])
    # speeding up is limited to 10 ms x 200 mm/s^2 per tick, slowing down to twice that
    # (the brake margin); the only larger step allowed is the final one to zero
    pairs = list(zip(seen, seen[1:], strict=False))
    ups = [b.speeds_mm_s[0] - a.speeds_mm_s[0] for a, b in pairs]
    downs = [-d for (a, b), d in zip(pairs, ups, strict=True) if b.speeds_mm_s[0] and d < 0]
    assert max(ups) <= 200.0 * 0.01 + 1
    assert max(downs) <= 2 * 200.0 * 0.01 + 1
    assert max(r.speeds_mm_s[0] for r in seen) == 300


@pytest.mark.parametrize(("cmd", "sign"), [(Left(90.0, 100.0), 1.0), (Right(45.0, 50.0), -1.0)])
def test_turn_uses_gyro_and_stops_at_angle(cmd: Left | Right, sign: float) -> None:
    # the fake gyro under-reads by 1/1.04, the thesis's correction factor restores it
    robot = FakeRobot()
    ex = _executor(robot)
    ex.run([cmd])
    assert math.degrees(robot.heading_rad) == pytest.approx(sign * cmd.angle_deg, abs=2.0)
    assert ex.pose.heading_deg == pytest.approx(math.degrees(robot.heading_rad), abs=0.5)


def test_arc_follows_radius() -> None:
    robot = FakeRobot(skid=1.0)  # a skid-free robot, so the arc geometry is checkable
    ex = _executor(robot)
    ex.run([ForwardArc(0, 500.0, 90.0, 100.0)])
    assert (robot.x_mm, robot.y_mm) == pytest.approx((500.0, 500.0), abs=15.0)
    assert ex.pose.x_mm == pytest.approx(robot.x_mm, abs=2.0)


@pytest.mark.parametrize("method", ["thesis", "fusion"])
def test_square_closes(method: str) -> None:
    robot = FakeRobot()
    ex = _executor(robot, method)
    ex.run(parse_script("FORWARD(900,100)\nLEFT(90,100)\n" * 4))
    assert math.hypot(robot.x_mm, robot.y_mm) < 40.0
    assert math.hypot(ex.pose.x_mm - robot.x_mm, ex.pose.y_mm - robot.y_mm) < 5.0


def test_delay_lasts_its_time_and_brake_stop_reach_drive() -> None:
    robot = FakeRobot()
    ex = _executor(robot)
    ex.run([Brake(), DelayMs(700.0), Stop()])
    assert robot.calls == ["brake", "coast"]
    assert robot.t == pytest.approx(0.71, abs=0.011)


def test_rides_through_short_link_outage() -> None:
    robot = FakeRobot()
    robot.fail_reads = 10
    ex = _executor(robot)
    ex.run([Forward(200.0, 100.0)])
    assert ex.stats.link_failures == 10
    assert robot.x_mm == pytest.approx(200.0, abs=5.0)


def test_gives_up_when_modules_stay_silent() -> None:
    robot = FakeRobot()
    robot.fail_reads = 10_000
    ex = _executor(robot, max_consecutive_link_failures=20)
    with pytest.raises(MotionError, match="stopped answering"):
        ex.run([Forward(200.0, 100.0)])


def test_fusion_heading_drift_shows_on_straight_line() -> None:
    # a gyro bias bends the fusion estimate while thesis-mode odometry stays straight (the
    # supervision's gyro check is off: this is about the estimators)
    results = {}
    unchecked = MotionConfig(supervision=SupervisionConfig(straight_gyro_max_dps=math.inf))
    for method in ("thesis", "fusion"):
        robot = FakeRobot()
        est = PoseEstimator(PoseMethod(method))
        ex = Executor(robot, _BiasedImu(robot, 0.02), robot, est, config=unchecked)  # type: ignore[arg-type]
        ex.run([Forward(500.0, 100.0)])
        results[method] = abs(ex.pose.heading_deg - math.degrees(robot.heading_rad))
    assert results["thesis"] < 0.5 < results["fusion"]


@pytest.mark.parametrize("bias_dps, aborts", [(0.5, False), (1.5, True), (20.0, True)])
def test_a_gyro_bias_the_wheels_do_not_see_ends_the_mission(bias_dps: float, aborts: bool) -> None:
    robot = FakeRobot()
    ex = Executor(robot, _BiasedImu(robot, math.radians(bias_dps)), robot)  # type: ignore[arg-type]
    if not aborts:
        ex.run([Forward(500.0, 100.0)])
        return
    with pytest.raises(MissionAborted, match="gyro and wheels disagree in a straight line"):
        ex.run([Forward(500.0, 100.0)])


def test_a_gyro_that_reads_a_turn_at_rest_ends_the_mission() -> None:
    robot = FakeRobot()
    ex = Executor(robot, _BiasedImu(robot, math.radians(3.0)), robot)  # type: ignore[arg-type]
    with pytest.raises(MissionAborted, match=r"gyro reads \+3.0 deg/s with the wheels still"):
        ex.run([DelayMs(1000)])


class _BiasedImu:
    def __init__(self, robot: FakeRobot, bias_rad_s: float) -> None:
        self.robot, self.bias = robot, bias_rad_s

    def read_imu(self):  # type: ignore[no-untyped-def]
        r = self.robot.read_imu()
        g = r.gyro_rad_s
        return type(r)((g[0], g[1], g[2] + self.bias), r.accel_g)


def test_unchanged_speeds_are_refreshed_not_repeated_every_tick() -> None:
    # the encoder read of every tick feeds the watchdog; the same speeds go out again
    # only every speed_refresh_s, a changed speed at once
    robot = FakeRobot()
    seen: list[TickRecord] = []
    ex = Executor(robot, robot, robot, config=MotionConfig(speed_refresh_s=0.1), on_tick=seen.append)
    ex.run([Forward(600.0, 100.0)])
    times = [t for t, _s in robot.sent]
    assert len(robot.sent) < 0.5 * ex.stats.ticks
    assert max(b - a for a, b in zip(times, times[1:], strict=False)) <= 0.1 + 0.011
    # what the controller was last told is what the loop wanted at every tick
    for rec in seen:
        last = [s for t, s in robot.sent if t <= rec.t_s + 1e-9] or [(0, 0, 0, 0)]  # at boot
        assert last[-1] == rec.speeds_mm_s


def test_speeds_go_out_again_after_a_controller_reboot_or_a_link_failure() -> None:
    robot = FakeRobot()
    ex = _executor(robot, speed_refresh_s=10.0)  # no periodic refresh: only the two causes
    ex.run([Forward(300.0, 100.0)])  # cruise, then settle with zero speeds
    n = len(robot.sent)
    ex.run([DelayMs(50.0)])  # no commands: nothing is sent
    assert len(robot.sent) == n
    robot.epoch += 1  # the controller rebooted: it lost its speeds
    robot.mode = "coast"
    ex._tick(lambda: (0, 0, 0, 0))
    assert len(robot.sent) == n + 1 and robot.mode == "speed"
    robot.fail_reads = 1
    ex._tick(lambda: (0, 0, 0, 0))  # the read fails: no command this tick
    ex._tick(lambda: (0, 0, 0, 0))
    assert len(robot.sent) == n + 2
    ex._tick(lambda: (0, 0, 0, 0))
    assert len(robot.sent) == n + 2
