import errno

import numpy as np
import pytest
from smbus2 import i2c_msg

import protocol
from emulator.bus import I2CBus
from emulator.clock import VirtualClock
from emulator.faults import FaultError, Faults, parse_fault_flag, scenario_fault
from emulator.smbus import SMBus
from tests.helpers import TestModule


@pytest.fixture
def rig():
    clock = VirtualClock()
    bus = I2CBus(clock)
    mod = TestModule(clock, powered=True)
    bus.attach(0x10, mod.slave)
    volts = []
    faults = Faults(clock, bus, np.random.default_rng(1), modules={"motor": mod},
                    set_battery_voltage=volts.append)
    clock.sleep(0.06)
    return clock, SMBus(bus), mod, faults, volts


def identify(smb):
    w = i2c_msg.write(0x10, protocol.request("IDENTIFY"))
    r = i2c_msg.read(0x10, 9)
    smb.i2c_rdwr(w, r)
    return bytes(r)


def test_corrupted_responses_fail_their_checksum_and_are_logged(rig):
    _, smb, mod, faults, _ = rig
    faults.corrupt(address=0x10, direction="response", rate=1.0, bits=1)
    for _ in range(20):
        with pytest.raises(protocol.FrameError):
            protocol.parse_response("IDENTIFY", identify(smb))
    hits = [r for r in faults.log if r.kind == "corrupt"]
    assert len(hits) == 20 and all(r.detail["direction"] == "response" for r in hits)
    assert mod.rx_errors == 0  # the module itself saw good requests


def test_corrupted_requests_are_rejected_by_the_module(rig):
    _, smb, mod, faults, _ = rig
    faults.corrupt(address=0x10, direction="request", rate=1.0, bits=1)
    identify(smb)
    assert mod.rx_errors == 1 and mod.rx_frames == 0


def test_corruption_window_and_rate(rig):
    clock, smb, _, faults, _ = rig
    faults.corrupt(address=0x10, rate=0.25, start_s=1.0, end_s=2.0)
    for _ in range(50):
        protocol.parse_response("IDENTIFY", identify(smb))  # before the window: clean
    clock.sleep(1.0 - clock.now())
    bad = 0
    for _ in range(400):
        try:
            protocol.parse_response("IDENTIFY", identify(smb))
        except protocol.FrameError:
            bad += 1
    assert 60 < bad < 140


def test_nack_window(rig):
    clock, smb, _, faults, _ = rig
    faults.nack(address=0x10, start_s=0.1, duration_s=0.5)
    identify(smb)
    clock.sleep(0.1 - clock.now())
    with pytest.raises(OSError) as info:
        identify(smb)
    assert info.value.errno == errno.EREMOTEIO
    clock.sleep(0.5)
    identify(smb)
    assert [r.kind for r in faults.log] == ["nack:armed", "nack"]
    assert faults.log[1].time_s == pytest.approx(0.1, abs=1e-3)


def test_reset_module_at_a_time(rig):
    clock, smb, mod, faults, _ = rig
    faults.reset_module("motor", at_s=0.5)
    clock.sleep(0.5 - clock.now())
    with pytest.raises(OSError):
        identify(smb)
    clock.sleep(0.06)
    w = i2c_msg.write(0x10, protocol.request("GET_STATUS"))
    r = i2c_msg.read(0x10, 15)
    smb.i2c_rdwr(w, r)
    assert protocol.parse_response("GET_STATUS", bytes(r))["reset_cause"] == 3
    assert faults.log[-1].kind == "reset_module" and faults.log[-1].time_s == pytest.approx(0.5)


def test_battery_profile_interpolates(rig):
    clock, _, _, faults, volts = rig
    faults.battery_profile([(0.0, 11.0), (1.0, 10.0)], step_s=0.1)
    clock.sleep(2.0)
    assert volts[0] == pytest.approx(11.0 - 0.07, abs=0.011)  # applied from now (t = 0.06 s)
    assert volts[-1] == pytest.approx(10.0)
    assert len(volts) == 11  # 0.06, 0.16, ... 1.06 s: the last one holds the end value


@pytest.mark.parametrize(
    "kind, params, message",
    [
        ("corrupt", {"address": 0x80}, "7-bit"),
        ("corrupt", {"address": 0x10, "direction": "sideways"}, "direction"),
        ("corrupt", {"address": 0x10, "rate": 1.5}, "rate"),
        ("corrupt", {"address": 0x10, "bits": 0}, "bits"),
        ("corrupt", {"address": 0x10, "start_s": 2.0, "end_s": 1.0}, "end_s"),
        ("corrupt", {"adress": 0x10}, "unknown parameter"),
        ("nack", {}, "address"),
        ("reset_module", {"module": "arm", "at_s": 1.0}, "no module 'arm'"),
        ("battery_profile", {"points": [(1.0, 11.0), (0.5, 10.0)]}, "increase"),
        ("battery_profile", {"points": "lots"}, "pairs"),
        ("teleport", {}, "unknown fault"),
    ],
)
def test_bad_faults_are_named(rig, kind, params, message):
    _, _, _, faults, _ = rig
    with pytest.raises(FaultError, match=message):
        faults.apply(kind, params)
    assert not [r for r in faults.log if r.kind.endswith(":armed")]


@pytest.mark.parametrize(
    "flag, kind, params",
    [
        ("corrupt:address=0x10,direction=response,rate=0.01",
         "corrupt", {"address": 16, "direction": "response", "rate": 0.01}),
        ("nack:address=17,start_s=2,duration_s=0.5",
         "nack", {"address": 17, "start_s": 2, "duration_s": 0.5}),
        ("battery_profile:points=0/11.1;10/9.2", "battery_profile",
         {"points": [[0, 11.1], [10, 9.2]]}),
        ("reset_module:module=motor,at_s=5", "reset_module", {"module": "motor", "at_s": 5}),
        # a vector: items without a pair are plain values
        ("sensor_bias:chip=l3gd20_0,bias=0;0;0.5,at_s=5", "sensor_bias",
         {"chip": "l3gd20_0", "bias": [0, 0, 0.5], "at_s": 5}),
    ],
)
def test_parse_fault_flag(flag, kind, params):
    assert parse_fault_flag(flag) == (kind, params)


@pytest.mark.parametrize("flag", [":address=1", "corrupt:address", "corrupt:=3"])
def test_bad_fault_flags(flag):
    with pytest.raises(FaultError):
        parse_fault_flag(flag)


def test_scenario_fault_table():
    assert scenario_fault({"type": "nack", "address": 17}, "faults[0]") == ("nack", {"address": 17})
    with pytest.raises(FaultError, match=r"faults\[2\]"):
        scenario_fault({"address": 17}, "faults[2]")


def test_same_seed_same_corruption():
    def run():
        clock = VirtualClock()
        bus = I2CBus(clock)
        mod = TestModule(clock, powered=True)
        bus.attach(0x10, mod.slave)
        faults = Faults(clock, bus, np.random.default_rng(7))
        clock.sleep(0.06)
        faults.corrupt(address=0x10, rate=0.3, bits=2)
        smb = SMBus(bus)
        return [identify(smb) for _ in range(50)]

    assert run() == run()


def test_every_kind_of_the_registry_is_an_api_method_with_its_parameters():
    import inspect

    from emulator.faults import FAULT_KINDS

    for name, kind in FAULT_KINDS.items():
        sig = inspect.signature(getattr(Faults, name))
        assert list(sig.parameters)[1:] == [p.name for p in kind.params], name
        assert getattr(Faults, name).__doc__ == kind.doc


def test_from_now_shifts_times_and_profile_points(rig):
    clock, _, _, faults, volts = rig
    clock.sleep(1.0 - clock.now())
    faults.apply("battery_profile", {"points": [(0.0, 11.0), (1.0, 10.0)], "step_s": 0.5},
                 from_now=True)
    faults.apply("nack", {"address": 0x10, "start_s": 0.5}, from_now=True)
    clock.sleep(2.5)
    assert volts == [pytest.approx(11.0), pytest.approx(10.5), pytest.approx(10.0)]
    assert faults.log[0].detail["points"] == [(1.0, 11.0), (2.0, 10.0)]
    assert faults.log[1].detail["start_s"] == pytest.approx(1.5)
