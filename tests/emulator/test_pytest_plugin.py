"""The pytest plugin, as a user's own test suite sees it."""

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
