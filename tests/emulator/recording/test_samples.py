"""What the truth's and the host estimate's samples become in a recording."""

from __future__ import annotations

import math
import struct

import pytest

from emulator.interfaces import BridgeMode
from emulator.plant.drivetrain import WHEEL_NAMES
from emulator.power.gpio import SWITCH_NAMES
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


# one sample of each kind, as the writer gets them back: every value of its type
TRUTH = ((0.5, -1.25, 3.0), (0.2, 0.0, -0.1),
         [(101.0 + i, 99.5, 0.4 * i, 0.25, int(BridgeMode.BRAKE), 31.5, i == 1) for i in range(4)],
         (11.9, 12.1, 0.93, 1.7, 11.8, 11.9, True, 7,
          {"sensor_power": True, "motor_logic_power": False, "motor_power": True}))
ESTIMATE = (3, 0.5, -1.2, 3.1, 0.5, -1.25, 3.0, (100, -100, 32767, -32768))


def _pack_truth(sample):
    pose, body, wheels, power = sample
    rails = sum(1 << i for i, on in enumerate(power[8].values()) if on)
    return samples.TRUTH_PACKING.pack(*pose, *body, *(v for w in wheels for v in w),
                                      *power[:8], rails)


def test_a_truth_sample_unpacks_to_what_was_packed():
    assert samples.unpack_truth(_pack_truth(TRUTH)) == TRUTH


def test_an_estimate_sample_unpacks_to_what_was_packed():
    packed = samples.ESTIMATE_PACKING.pack(*ESTIMATE[:7], *ESTIMATE[7])
    assert samples.unpack_estimate(packed) == ESTIMATE


@pytest.mark.parametrize("packing", [samples.TRUTH_PACKING, samples.ESTIMATE_PACKING],
                         ids=["truth", "estimate"])
def test_a_cut_sample_is_an_error(packing):
    with pytest.raises(struct.error):
        (samples.unpack_truth if packing is samples.TRUTH_PACKING else samples.unpack_estimate)(
            bytes(packing.size - 1))


def test_the_truth_sampler_packs_what_the_emulator_reads():
    """Every value of a sample as the emulator holds it (the rails in SWITCH_NAMES order)."""
    from emulator.emulator import Emulator
    from emulator.recording.feed import Feed
    from emulator.recording.truth import TruthSampler

    emu = Emulator(seed=2)
    emu.run_for(0.5)

    class Keep:  # a feed's sink that keeps nothing
        port = None

        def send(self, batch):
            pass

        def close(self):
            return {}

    sampler = TruthSampler(Feed(Keep()), emu)
    pose, body, wheels, power = samples.unpack_truth(sampler._packed())
    assert pose == tuple(float(v) for v in emu.truth.pose)
    assert body == (emu.body.vx_m_s, emu.body.vy_m_s, emu.body.yaw_rate_rad_s)
    assert [(w[0], w[2], w[3], w[4], w[5], w[6]) for w in wheels] == [
        (w.speed_mm_s, w.current_a, w.bridge.duty, int(w.bridge.mode), w.bridge.tj_c, w.alert)
        for w in emu.wheels]
    p = emu.power
    assert power == (p.battery.terminal_v, p.battery.ocv_v, p.battery.soc, p.battery.current_a,
                     p.motor_line_v, p.logic_line_v, p.cutoff.on, p.cutoff.transitions, p.rail_on)
    assert list(power[8]) == list(SWITCH_NAMES)
