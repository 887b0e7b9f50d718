"""What the truth's and the host estimate's samples become in a recording."""

from __future__ import annotations

import math

import pytest

from emulator.interfaces import BridgeMode
from emulator.plant.drivetrain import WHEEL_NAMES
from emulator.recording import samples, schemas


def _keys(schema: dict) -> list[str]:
    return list(schema["properties"])


def test_a_body_record_is_in_degrees():
    rec = samples.body_record((1.0, -2.0, math.pi / 2), (0.3, -0.01, math.radians(45.0)))
    assert list(rec) == _keys(schemas.BODY)
    assert rec["heading_deg"] == pytest.approx(90.0) and rec["yaw_rate_dps"] == pytest.approx(45.0)
    assert (rec["x_m"], rec["y_m"], rec["vx_m_s"], rec["vy_m_s"]) == (1.0, -2.0, 0.3, -0.01)


def test_a_wheels_record_has_a_column_per_quantity_in_wheel_order():
    wheels = [(100.0 + i, 90.0 + i, 0.5 * i, 0.1 * i, int(BridgeMode.BRAKE) if i == 3 else
               int(BridgeMode.FORWARD), 30.0 + i, i == 2) for i in range(4)]
    rec = samples.wheels_record(wheels)
    assert list(rec) == _keys(schemas.WHEELS)
    assert rec["names"] == list(WHEEL_NAMES)
    assert rec["rim_speed_mm_s"] == [100.0, 101.0, 102.0, 103.0]
    assert rec["slip_mm_s"] == [10.0] * 4  # rim minus ground
    assert rec["bridge_mode"] == ["FORWARD"] * 3 + ["BRAKE"]
    assert rec["bridge_alert"] == [False, False, True, False]
    assert rec["bridge_temperature_c"] == [30.0, 31.0, 32.0, 33.0]


def test_a_power_record_names_each_value():
    rec = samples.power_record((9.2, 9.5, 0.1, 2.5, 0.0, 9.1, True, 3, {"motor": False}))
    assert list(rec) == _keys(schemas.POWER)
    assert rec["pack_v"] == 9.2 and rec["cutoff_on"] is True and rec["cutoff_transitions"] == 3
    assert rec["rails"] == {"motor": False}


@pytest.mark.parametrize(("h", "th", "heading_deg", "error_deg"), [
    (0.0, 0.0, 0.0, 0.0),
    (math.radians(370.0), math.radians(10.0), 10.0, 0.0),  # wrapped, no error
    (math.radians(179.0), math.radians(-179.0), 179.0, 2.0),  # across the wrap: 2 deg, not 358
    (math.radians(-90.0), math.radians(-80.0), -90.0, 10.0),
])
def test_a_tick_record_wraps_the_heading_and_its_error(h, th, heading_deg, error_deg):
    rec = samples.tick_record((7, 3.0, 4.0, h, 0.0, 0.0, th, (100, 100, -100, -100)))
    assert list(rec) == _keys(schemas.ESTIMATE)
    assert rec["line"] == 7 and rec["commanded_speeds_mm_s"] == [100, 100, -100, -100]
    assert rec["error_position_m"] == pytest.approx(5.0)
    assert rec["heading_deg"] == pytest.approx(heading_deg)
    assert rec["error_heading_deg"] == pytest.approx(error_deg)
