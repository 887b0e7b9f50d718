"""emulator.strategies: schedules drawn from the fault registry, shrinking toward mild."""

from random import Random

import pytest
from hypothesis import HealthCheck, find, given, settings

from emulator import Emulator
from emulator.faults import FAULT_KINDS, FaultError, check_fault
from emulator.strategies import PARTS, fault_of, fault_schedules, kind_names

SPAN = (0.0, 20.0)
QUICK = settings(max_examples=60, database=None, deadline=None,
                 suppress_health_check=[HealthCheck.too_slow])


def _times(params):
    return [v for k, v in params.items() if k in ("start_s", "at_s")]


@pytest.mark.parametrize("kind", sorted(FAULT_KINDS))
def test_every_registry_kind_draws_faults_the_robot_accepts(kind):
    emu = Emulator(seed=0)
    drawn = []

    @QUICK
    @given(fault_of(kind, span_s=SPAN))
    def check(fault):
        name, params = fault
        assert name == kind
        check_fault(name, params)  # the registry's own check: types, bounds, choices
        assert all(SPAN[0] <= t <= SPAN[1] for t in _times(params))
        drawn.append(fault)

    check()
    for name, params in drawn[:10]:  # and the robot applies them (targets exist)
        emu.faults.apply(name, params)


@pytest.mark.parametrize("options, allowed", [
    ({"kinds": ["nack"]}, {"nack"}),
    ({"kinds": ["nack", "corrupt"], "exclude": ["nack"]}, {"corrupt"}),
    ({"modules": ["battery"]}, {"corrupt", "nack", "battery_profile"}),
    ({"modules": ["sensor"], "kinds": ["sensor_bias", "lock_wheel", "reset_module"]},
     {"sensor_bias", "reset_module"}),
])
def test_options_choose_the_kinds(options, allowed):
    assert set(kind_names(options.get("kinds"), options.get("exclude", ()),
                          options.get("modules", PARTS))) == allowed


@pytest.mark.parametrize("modules, key, values", [
    (["battery"], "address", {0x48}),
    (["motor"], "address", {0x10}),
    (["sensor"], "module", {"sensor"}),
])
def test_modules_choose_the_targets(modules, key, values):
    seen = set()

    @QUICK
    @given(fault_schedules(modules=modules, max_faults=2, span_s=SPAN))
    def check(schedule):
        for _, params in schedule:
            if key in params:
                seen.add(params[key])

    check()
    assert seen and seen <= values


def test_a_schedule_has_at_most_max_faults():
    @QUICK
    @given(fault_schedules(max_faults=2, span_s=SPAN))
    def check(schedule):
        assert len(schedule) <= 2

    check()


@pytest.mark.parametrize("condition, minimal", [
    # fewer faults, the registry's first kind and target, the earliest time, the mildest rate
    (lambda s: any(k == "corrupt" and p["rate"] >= 0.25 for k, p in s),
     [("corrupt", {"address": 0x10, "direction": "response", "rate": 0.25, "bits": 1,
                   "start_s": 0.0, "end_s": 0.0})]),
    # a later time shrinks to the earliest that still holds; a grip toward 1 (milder)
    (lambda s: any(k == "wheel_slip" and p["start_s"] >= 3.0 and p["grip"] <= 0.5
                   for k, p in s),
     [("wheel_slip", {"wheel": "left_front", "grip": 0.5, "start_s": 3.0, "duration_s": 0.0})]),
    # a signed bias shrinks toward 0 on each axis
    (lambda s: any(k == "sensor_bias" and abs(p["bias"][2]) >= 2 for k, p in s),
     [("sensor_bias", {"chip": "lis3dh_0", "bias": [0.0, 0.0, 2.0], "at_s": 0.0})]),
])
def test_shrinking_moves_toward_fewer_earlier_shorter_milder_faults(condition, minimal):
    found = find(fault_schedules(max_faults=3, span_s=SPAN), condition,
                 settings=settings(max_examples=2000, database=None), random=Random(0))
    assert found == minimal


@pytest.mark.parametrize("options, message", [
    ({"kinds": ["nope"]}, "unknown fault 'nope'"),
    ({"kinds": ["nack"], "exclude": ["nack"]}, "no fault kind left"),
    ({"max_faults": -1}, "max_faults must be"),
    ({"span_s": (5.0, 1.0)}, "span_s must be 0 <= start_s < end_s"),
    ({"span_s": (0.0, float("inf"))}, "span_s must be"),
    ({"modules": ["wheels"]}, "modules must be some of motor, sensor, battery"),
])
def test_bad_options_are_named(options, message):
    with pytest.raises((FaultError, ValueError), match=message):
        fault_schedules(**options)
