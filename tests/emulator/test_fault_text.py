"""A fault written as text for the user: the --fault flag and the [[faults]] table read back."""

import tomllib

import pytest
from hypothesis import HealthCheck, given, settings

from emulator.faults import (
    FAULT_KINDS,
    format_fault_flag,
    format_fault_table,
    parse_fault_flag,
    scenario_fault,
)
from emulator.strategies import fault_schedules


@settings(max_examples=200, database=None, deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(fault_schedules(max_faults=3, span_s=(0.0, 40.0)))
def test_flag_and_table_read_back_as_the_same_fault(schedule):
    for kind, params in schedule:
        bound = FAULT_KINDS[kind].bind(params)
        flag_kind, flag_params = parse_fault_flag(format_fault_flag(kind, params))
        assert flag_kind == kind and FAULT_KINDS[kind].bind(flag_params) == bound
        table = tomllib.loads(format_fault_table(kind, params))["faults"][0]
        t_kind, t_params = scenario_fault(table, "faults[0]")
        assert t_kind == kind
        assert FAULT_KINDS[kind].bind(t_params) == {
            k: [tuple(x) for x in v] if k == "points" else v for k, v in bound.items()}


@pytest.mark.parametrize("kind, params, flag", [
    ("corrupt", {"address": 0x10, "rate": 0.25, "end_s": None}, "corrupt:address=0x10,rate=0.25,end_s=none"),
    ("sensor_bias", {"chip": "l3gd20_0", "bias": [0.0, 0.0, 5.0], "at_s": 20.0},
     "sensor_bias:chip=l3gd20_0,bias=0;0;5,at_s=20"),
    ("battery_profile", {"points": [[0.0, 11.1], [10.0, 9.2]]}, "battery_profile:points=0/11.1;10/9.2"),
    ("lock_wheel", {}, "lock_wheel"),
])
def test_flag_text(kind, params, flag):
    assert format_fault_flag(kind, params) == flag
