"""Every fault kind through a whole Emulator, as a test author would use it."""

import errno

import pytest

from emulator import Emulator
from emulator.faults import FaultError
from protocol import ErrorCode, ProtocolError
from tests.helpers import module_call

M, S = 0x10, 0x11


@pytest.fixture
def emu():
    e = Emulator(seed=4)
    e.run_for(0.3)  # both modules booted
    return e


def drive(emu, speed_mm_s, seconds):
    t_end = emu.clock.now() + seconds
    while emu.clock.now() < t_end:  # keep the watchdog fed
        module_call(emu, M, "SET_SPEED", speeds_mm_s=[speed_mm_s] * 4)
        emu.run_for(0.1)


def test_lock_wheel_stops_that_wheel_only(emu):
    emu.faults.lock_wheel(wheel="left_front", start_s=emu.clock.now())
    drive(emu, 200, 0.6)
    speeds = module_call(emu, M, "GET_SPEED")["speeds_mm_s"]
    assert speeds[0] == 0
    assert all(abs(v - 200) < 40 for v in speeds[1:]), speeds
    assert [r.kind for r in emu.faults.log] == ["lock_wheel"]


def test_wheel_slip_spins_the_tyre_faster_than_the_ground(emu):
    emu.faults.wheel_slip(wheel=0, grip=0.02, start_s=emu.clock.now())
    module_call(emu, M, "SET_DUTY", duties_permille=[900, 0, 0, 0])
    emu.run_for(0.3)
    w = emu.wheels[0]
    assert w.speed_mm_s > 300 and abs(emu.truth.velocity_m_s[0]) * 1000 < 0.3 * w.speed_mm_s


def test_encoder_dropout_freezes_then_resumes_without_a_jump(emu):
    drive(emu, 200, 0.3)
    t = emu.clock.now()
    emu.faults.encoder_dropout(wheel=2, start_s=t, duration_s=0.3)
    emu.run_for(0.01)
    frozen = module_call(emu, M, "GET_ENCODERS")["counts"][2]
    drive(emu, 200, 0.15)  # two commands, 0.2 s: still inside the dropout
    assert module_call(emu, M, "GET_ENCODERS")["counts"][2] == frozen
    emu.run_for(0.1)
    after = module_call(emu, M, "GET_ENCODERS")["counts"][2]
    assert 0 < after - frozen < 200  # counting again from the frozen value, no catch-up


def test_encoder_glitch_adds_exact_counts(emu):
    before = emu.wheels[1].encoder_count()
    emu.faults.encoder_glitch(wheel=1, counts=-123, at_s=emu.clock.now())
    emu.run_for(0.01)
    assert emu.wheels[1].encoder_count() - before == -123


@pytest.mark.parametrize("cause", ["overcurrent", "thermal"])
def test_bridge_alert_latches_and_blocks_driving(emu, cause):
    emu.faults.bridge_alert(wheel=3, cause=cause, at_s=emu.clock.now())
    emu.run_for(0.05)
    assert module_call(emu, M, "GET_DRIVE")["alert"] == 0b1000
    with pytest.raises(ProtocolError) as info:
        module_call(emu, M, "SET_SPEED", speeds_mm_s=[100] * 4)
    assert info.value.code is ErrorCode.NOT_ALLOWED
    if cause == "thermal":  # still hot: the cause persists
        with pytest.raises(ProtocolError):
            module_call(emu, M, "CLEAR_FAULTS")
    else:
        module_call(emu, M, "CLEAR_FAULTS")
        module_call(emu, M, "SET_SPEED", speeds_mm_s=[100] * 4)


def test_chip_absent_from_boot_clears_presence_and_sets_sensor_missing():
    emu = Emulator(seed=1, scenario={"faults": [{"type": "chip_fail", "chip": "l3gd20_1"}]})
    emu.run_for(0.3)
    present = module_call(emu, S, "GET_PRESENCE")["present"]
    assert not present & (1 << 3) and present & (1 << 2)
    assert module_call(emu, S, "GET_STATUS")["faults"] & 1


def test_chip_failing_mid_run_counts_internal_bus_errors(emu):
    assert module_call(emu, S, "GET_STATUS")["faults"] & 0b010 == 0
    emu.faults.chip_fail(chip="l3gd20_0", start_s=emu.clock.now())
    emu.run_for(0.1)
    assert module_call(emu, S, "GET_STATUS")["faults"] & 0b010


def test_sensor_stuck_repeats_one_sample(emu):
    emu.faults.sensor_stuck(chip="l3gd20_0", start_s=emu.clock.now(), duration_s=0.5)
    emu.run_for(0.05)
    seen = set()
    for _ in range(10):
        seen.add(tuple(module_call(emu, S, "GET_IMU", unit=0)["gyro"]))
        emu.run_for(0.02)
    assert len(seen) == 1
    emu.run_for(0.5)
    seen = {tuple(module_call(emu, S, "GET_IMU", unit=0)["gyro"]) for _ in range(1)}
    for _ in range(5):
        emu.run_for(0.02)
        seen.add(tuple(module_call(emu, S, "GET_IMU", unit=0)["gyro"]))
    assert len(seen) > 1


def test_sensor_bias_shifts_the_gyro_output(emu):
    def mean_z(n=30):
        total = 0
        for _ in range(n):
            total += module_call(emu, S, "GET_IMU", unit=0)["gyro"][2]
            emu.run_for(0.01)
        return total / n

    before = mean_z()
    emu.faults.sensor_bias(chip="l3gd20_0", bias=(0.0, 0.0, 5.0), at_s=emu.clock.now())
    after = mean_z()
    assert after - before == pytest.approx(5.0 / 8.75e-3, rel=0.1)  # 5 dps at 8.75 mdps/digit


def test_branch_stuck_closed_spoils_the_sweep(emu):
    emu.run_for(0.2)
    assert module_call(emu, S, "GET_PROXIMITY")["valid"] == 0xFFF
    emu.faults.branch_stuck_closed(sensor=1, at_s=emu.clock.now())
    emu.run_for(0.3)
    assert module_call(emu, S, "GET_PROXIMITY")["valid"] != 0xFFF


def test_reset_sensor_module(emu):
    emu.faults.reset_module("sensor", at_s=emu.clock.now() + 0.01)
    emu.run_for(0.02)
    with pytest.raises(OSError) as info:
        module_call(emu, S, "IDENTIFY")
    assert info.value.errno == errno.EREMOTEIO
    emu.run_for(0.25)
    assert module_call(emu, S, "GET_STATUS")["reset_cause"] == 3


def test_slow_module_answers_busy_first(emu):
    emu.faults.slow_module("motor", factor=20.0, at_s=emu.clock.now())
    emu.run_for(0.001)
    with pytest.raises(ProtocolError) as info:
        module_call(emu, M, "IDENTIFY", wait_s=100e-6)
    assert info.value.code is ErrorCode.BUSY
    assert module_call(emu, M, "IDENTIFY", wait_s=1.1e-3)["module"] == ord("M")


def test_battery_profile_cuts_off_and_recovers():
    emu = Emulator(seed=0)
    emu.faults.battery_profile([(0.0, 11.1), (1.0, 9.2), (2.0, 9.2), (3.0, 9.8)])
    emu.run_for(0.5)
    module_call(emu, M, "IDENTIFY")
    emu.run_for(1.5)
    with pytest.raises(OSError):
        module_call(emu, M, "IDENTIFY")
    assert emu.bus.read_byte(0x48) is not None  # the AS1540 stays on the auxiliary line
    emu.run_for(1.5)
    assert module_call(emu, M, "GET_STATUS")["reset_cause"] == 2


@pytest.mark.parametrize(
    "kind, params, message",
    [
        ("lock_wheel", {"wheel": 7}, "wheel must be"),
        ("wheel_slip", {"wheel": 0, "grip": 0.0}, "grip"),
        ("chip_fail", {"chip": "lis3dh_9"}, "no chip 'lis3dh_9'"),
        ("sensor_bias", {"chip": "tmp421", "bias": [1, 2, 3]}, "no measurement"),
        ("sensor_bias", {"chip": "l3gd20_0", "bias": [1, 2]}, "three numbers"),
        ("branch_stuck_closed", {"sensor": 12}, r"sensor=12 must be <= 11"),
        ("bridge_alert", {"wheel": 0, "cause": "boredom"}, "cause"),
        ("encoder_glitch", {"wheel": 0, "counts": 1.5}, "whole number"),
        ("reset_module", {"module": "motor", "at_s": -1.0}, "at_s=-1.0 must be >= 0"),
    ],
)
def test_bad_plant_and_chip_faults(emu, kind, params, message):
    with pytest.raises(FaultError, match=message):
        emu.faults.apply(kind, params)


def test_scenario_fault_error_names_the_entry_and_file(tmp_path):
    p = tmp_path / "bad_faults.toml"
    p.write_text('[[faults]]\ntype = "lock_wheel"\nwheel = "middle"\n')
    with pytest.raises(Exception) as info:
        Emulator(scenario=p)
    assert "faults[0]" in str(info.value) and "bad_faults.toml" in str(info.value)


@pytest.mark.timeout(120)
def test_docs_faults_md_is_current():
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "docs/gen_faults_md.py", "--check"], capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stdout + res.stderr
