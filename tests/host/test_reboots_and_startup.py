"""Every reboot of either module is seen and the module configured again; start-up rides
through a noisy link; the power-loss path reports the cutoff in one line."""

from __future__ import annotations

import pytest

from host.health import RobotHealth
from host.motion import PowerLost
from host.motion.supervision import SupervisionConfig
from tests.host.emu_helpers import make_emulator, make_robot

FAST_GYRO = {"accel_fs_g": 2, "gyro_fs_dps": 2000, "odr_hz": 100}


def _drive_loop(robot, until_s: float, status_every_s: float) -> None:  # type: ignore[no-untyped-def]
    """What the motion loop does: encoders and IMU every 10 ms, GET_STATUS now and then."""
    next_status = robot.clock.now()
    while robot.clock.now() < until_s:
        for read in (robot.motor.read_encoders, lambda: robot.sensors.imu_raw(0)):
            try:
                read()
            except Exception:  # a rebooting module NACKs for up to 200 ms
                pass
        if robot.clock.now() >= next_status:
            next_status += status_every_s
            for drv in (robot.motor, robot.sensors):
                try:
                    drv.status()
                except Exception:
                    pass
        robot.clock.sleep(0.01)


@pytest.mark.timeout(60)
@pytest.mark.parametrize("status_every_s", [0.5, float("inf")])
@pytest.mark.parametrize("module", ["sensor", "motor"])
def test_every_reboot_is_detected_and_the_module_reconfigured(module: str,
                                                              status_every_s: float) -> None:
    # without status polls the driver sees a reboot by itself (an IMU seq or encoder
    # timestamp going back), and must compare with the uptime the module should have now
    emu = make_emulator()
    for at_s in (2.0, 4.0, 6.0):
        emu.faults.reset_module(module, at_s=at_s)
    # the second reboot is first seen later after its boot than the first one was
    emu.faults.nack(address=0x11 if module == "sensor" else 0x10, start_s=4.0, duration_s=0.6)
    robot = make_robot(emu, imu_config=FAST_GYRO, watchdog_ms=300)
    robot.start()
    _drive_loop(robot, 7.0, status_every_s)
    drv = robot.sensors if module == "sensor" else robot.motor
    assert drv.reboots == 3
    assert emu.modules["sensor_module"].gyro_fs_dps == 2000
    assert emu.modules["motor_controller"].watchdog_ms == 300


@pytest.mark.timeout(60)
@pytest.mark.parametrize("seed", range(5))
def test_start_rides_through_half_the_responses_corrupted(seed: int) -> None:
    emu = make_emulator(seed)
    for address in (0x10, 0x11):
        emu.faults.corrupt(address=address, direction="response", rate=0.5)
    robot = make_robot(emu, imu_config=FAST_GYRO)
    ids = robot.start()
    assert set(ids) == {"motor", "sensor"}
    assert emu.modules["sensor_module"].gyro_fs_dps == 2000


@pytest.mark.timeout(60)
def test_cutoff_is_seen_on_the_logic_line_while_the_adc_answers() -> None:
    emu = make_emulator()
    robot = make_robot(emu)
    robot.start()
    health = RobotHealth(robot.motor, robot.sensors, robot.battery, robot.clock)
    health.power_check()  # powered: nothing to say
    emu.power.set_battery_voltage(9.2)
    with pytest.raises(PowerLost, match=r"^undervoltage cutoff at \d+\.\d s, pack 9\.\d\d V$"):
        health.power_check()


@pytest.mark.timeout(60)
@pytest.mark.parametrize("policy", ["warn", "abort"])
def test_a_lost_battery_adc_is_an_event_and_the_policy_says_what_follows(policy: str) -> None:
    emu = make_emulator()
    robot = make_robot(emu)
    robot.start()
    cfg = SupervisionConfig(on_battery_adc_lost=policy, battery_adc_lost_polls=3)
    health = RobotHealth(robot.motor, robot.sensors, robot.battery, robot.clock, cfg)
    emu.faults.nack(address=0x48, start_s=emu.clock.now(), duration_s=1.0)
    said = [health.power_check() for _ in range(4)]
    lost = "battery ADC lost at"
    if policy == "abort":
        assert said[:2] == [None, None] and said[2] is not None and said[2].startswith(lost)
        assert health.log == []
    else:
        assert said == [None] * 4
        assert len(health.log) == 1 and health.log[0].startswith(lost)
        assert "carrying on (on_battery_adc_lost = warn)" in health.log[0]
    robot.clock.sleep(1.1)  # the ADC answers again
    assert health.power_check() is None
    assert health.log[-1].startswith("battery ADC answers again at")


def test_an_unknown_adc_lost_policy_is_refused() -> None:
    emu = make_emulator()
    robot = make_robot(emu)
    with pytest.raises(ValueError, match="on_battery_adc_lost must be one of"):
        RobotHealth(robot.motor, robot.sensors, robot.battery, robot.clock,
                    SupervisionConfig(on_battery_adc_lost="ignore"))


# (last uptime ms, its host time s, now s, new uptime ms, taken for a reboot)
UPTIME_CASES = [
    (5_000, 10.0, 10.002, 4_997, False),  # a latched timestamp a few ms older: no reboot
    (5_000, 10.0, 10.002, 4_899, True),   # more than the slack older
    (5_000, 10.0, 12.0, 6_000, True),     # two seconds on, the module shows one: it rebooted
    (5_000, 10.0, 12.0, 6_860, False),    # within the rate tolerance and the slack
    (50, 1.0, 1.001, 0, False),           # a young module: nothing below 0
    (2**32 - 10, 1.0, 1.02, 5, False),    # the 32-bit uptime wrapped
]


@pytest.mark.parametrize(("last_ms", "last_t_s", "now_s", "new_ms", "rebooted"), UPTIME_CASES)
def test_an_uptime_going_back_is_a_reboot_beyond_the_slack(last_ms, last_t_s, now_s, new_ms,
                                                           rebooted):
    from host.drivers.base import uptime_floor_ms, uptime_went_back

    floor = uptime_floor_ms(last_ms, last_t_s, now_s)
    assert floor is not None and uptime_went_back(new_ms, floor) is rebooted


@pytest.mark.timeout(60)
def test_encoders_right_after_a_status_poll_send_no_second_status():
    """The encoders' latched timestamp trails GET_STATUS's uptime by up to a motor tick."""
    emu = make_emulator(seed=2)
    robot = make_robot(emu)
    robot.start()
    stats = robot.motor.client.stats
    for _ in range(50):
        robot.motor.status()
        before = stats.calls
        robot.motor.read_encoders()
        assert stats.calls == before + 1  # GET_ENCODERS alone
        robot.clock.sleep(0.0037)  # lands anywhere in the 10 ms motor tick
    assert robot.motor.reboots == 0
