"""The pytest plugin, as a user's own test suite sees it."""

import pytest

# each test runs pytest as a process: pytest-timeout stops one that hangs
pytestmark = pytest.mark.timeout(300)

USER_TESTS = '''
import pytest
import protocol
from smbus2 import i2c_msg


def identify(bus, address):
    bus.i2c_rdwr(i2c_msg.write(address, protocol.request("IDENTIFY")))
    r = i2c_msg.read(address, 9)
    bus.i2c_rdwr(r)
    return protocol.parse_response("IDENTIFY", bytes(r))


def test_default_robot(emulated_robot, robot_bus):
    emulated_robot.clock.sleep(0.3)
    assert identify(robot_bus, 0x10)["module"] == ord("M")
    assert robot_bus is emulated_robot.bus


@pytest.mark.robot_scenario("slow.toml", seed=7)
def test_scenario_marker(emulated_robot):
    assert emulated_robot.seed == 7
    emulated_robot.clock.sleep(0.3)
    assert emulated_robot.modules["motor_controller"].boot_time_s == 0.25
'''


ASYNC_USER_TESTS = '''
import asyncio
import pytest
from host.aio import AsyncMotorController
from host.link import NoAcknowledge


@pytest.mark.asyncio
async def test_runs_in_robot_time(virtual_robot, motor_client):
    loop = asyncio.get_running_loop()
    assert loop.time() == virtual_robot.clock.now() == 0.0
    await asyncio.sleep(30.0)
    assert virtual_robot.clock.now() == 30.0
    motor = AsyncMotorController(motor_client)
    assert (await motor.status()).uptime_ms >= 29_900


@pytest.mark.asyncio
@pytest.mark.robot_scenario("slow.toml", seed=7)
async def test_marker_and_timeouts(virtual_robot, sensor_client):
    assert virtual_robot.seed == 7
    with pytest.raises(NoAcknowledge):
        await sensor_client.call("IDENTIFY")  # still booting at t = 0
    with pytest.raises(TimeoutError):
        async with asyncio.timeout(0.3):
            await asyncio.sleep(3600)
    assert (await sensor_client.call("IDENTIFY"))["module"] == ord("S")


@pytest.mark.asyncio
async def test_other_async_tests_keep_a_normal_loop():
    loop = asyncio.get_running_loop()
    assert type(loop).__name__ != "VirtualTimeLoop"
    t0 = loop.time()
    await asyncio.sleep(0.01)
    assert loop.time() - t0 >= 0.01
'''


def _ini(pytester):
    pytester.makeini("[pytest]\nasyncio_default_fixture_loop_scope = function\n")


def test_fixtures_and_marker(pytester):
    _ini(pytester)
    pytester.makepyfile(test_user=USER_TESTS)
    pytester.makefile(".toml", slow="[motor_controller]\nboot_time_s = 0.25\n")
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(passed=2)


def test_marker_is_registered(pytester):
    _ini(pytester)
    result = pytester.runpytest_subprocess("--markers")
    result.stdout.fnmatch_lines(["*robot_scenario*"])


def test_async_tests_run_in_the_robots_virtual_time(pytester):
    _ini(pytester)
    pytester.makepyfile(test_user_async=ASYNC_USER_TESTS)
    pytester.makefile(".toml", slow="[motor_controller]\nboot_time_s = 0.25\n")
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "-W", "error::DeprecationWarning")
    result.assert_outcomes(passed=3)


BUNDLED_USER_TESTS = '''
import pytest


@pytest.mark.robot_scenario("v2", seed=4)
def test_bundled_by_name(emulated_robot):
    assert emulated_robot.seed == 4 and emulated_robot.scenario.source.endswith("v2.toml")


@pytest.mark.robot_scenario("undervoltage.toml")
def test_bundled_by_file_name(emulated_robot):
    assert emulated_robot.scenario.source.endswith("undervoltage.toml")


@pytest.mark.robot_scenario("default")
def test_a_file_beside_the_test_wins(emulated_robot):
    assert emulated_robot.modules["motor_controller"].boot_time_s == 0.25


@pytest.mark.robot_scenario("low_battery.toml")
def test_unknown_scenario(emulated_robot):
    pass
'''


def test_marker_takes_bundled_scenarios_by_name(pytester):
    _ini(pytester)
    pytester.makepyfile(test_user_bundled=BUNDLED_USER_TESTS)
    pytester.makefile("", default="[motor_controller]\nboot_time_s = 0.25\n")
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(passed=3, errors=1)
    # the bad name: one line naming the file looked for and the bundled names, no traceback
    result.stdout.fnmatch_lines(["*robot_scenario('low_battery.toml'): no such file (*low_battery.toml)"
                                 " and no bundled scenario of that name (bundled: default, "
                                 "undervoltage, v2)"])
    assert "Traceback" not in result.stdout.str()
