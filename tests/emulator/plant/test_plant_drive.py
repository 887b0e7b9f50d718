"""Drive train: motor figures, bridge modes and protections, current sensing, encoder."""

from __future__ import annotations

import math

import numpy as np
import pytest

from emulator.interfaces import BridgeMode
from emulator.plant.acs712 import CurrentSensorParams
from emulator.plant.adc import ADC_BITS, CURRENT_DIVIDER, KinetisADC, current_from_code
from emulator.plant.encoder import COUNTS_PER_REV, QuadratureEncoder
from emulator.plant.hbridge import ALERT_OVERCURRENT, ALERT_THERMAL, BridgePair
from emulator.plant.motor import GearMotor
from emulator.plant.wheel import Wheel, make_wheel

DT = 0.001


def lifted_wheel(seed: int = 0, **acs: float) -> Wheel:
    return make_wheel("w", 0.114, GearMotor(), BridgePair(), np.random.default_rng(seed),
                      current_sensor=CurrentSensorParams(**acs))


def spin(w: Wheel, line_v: float, t_s: float, *, locked: bool = False) -> None:
    """Integrate a wheel off the ground (no tyre force) for t_s."""
    for _ in range(round(t_s / DT)):
        w.update_drive(line_v, DT)
        if locked:
            w.omega_rad_s = 0.0
        else:
            w.omega_rad_s += DT * w.torque_nm / w.inertia_kg_m2
        w.angle_rad += w.omega_rad_s * DT


# -- motor ------------------------------------------------------------------------------

def test_motor_free_speed_and_current_at_12v() -> None:
    m = GearMotor()
    omega = 0.0
    j = m.reflected_inertia_kg_m2 + 1.8e-4
    for _ in range(3000):
        i = m.current_a(12.0, omega)
        omega += DT * m.wheel_torque_nm(i, omega) / j
    rpm = omega * 60 / (2 * math.pi)
    assert rpm == pytest.approx(150.0, rel=0.10)
    assert m.current_a(12.0, omega) == pytest.approx(0.3, rel=0.10)


def test_motor_stall_current_and_torque_at_12v() -> None:
    m = GearMotor()
    i = m.current_a(12.0, 0.0)
    assert i == pytest.approx(5.0, rel=0.10)
    assert m.wheel_torque_nm(i, 0.0) == pytest.approx(1.4, rel=0.10)


def test_lifted_wheel_through_the_bridges_reaches_free_speed() -> None:
    w = lifted_wheel()
    w.set_bridge(BridgeMode.FORWARD, 1000)
    spin(w, 12.0, 2.0)
    assert w.omega_rad_s * 60 / (2 * math.pi) == pytest.approx(150.0, rel=0.10)
    assert w.current_a == pytest.approx(0.3, rel=0.10)


def test_locked_wheel_draws_about_5_a() -> None:
    w = lifted_wheel()
    w.set_bridge(BridgeMode.FORWARD, 1000)
    spin(w, 12.0, 0.05, locked=True)
    assert w.current_a == pytest.approx(5.0, rel=0.10)


# -- bridge -----------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("mode", "duty", "sign"),
    [(BridgeMode.FORWARD, 500, 1), (BridgeMode.REVERSE, 500, -1), (BridgeMode.FORWARD, 250, 1)],
)
def test_bridge_direction_and_duty_scale_the_speed(mode: BridgeMode, duty: int, sign: int) -> None:
    w = lifted_wheel()
    w.set_bridge(mode, duty)
    spin(w, 12.0, 2.0)
    expected = sign * (duty / 1000 * 12.0 - 0.3 * 2.65) / w.motor.ke_wheel
    assert w.omega_rad_s == pytest.approx(expected, rel=0.05)


def test_brake_stops_a_spinning_wheel_faster_than_coasting() -> None:
    def stop_time(mode: BridgeMode) -> float:
        w = lifted_wheel()
        w.set_bridge(BridgeMode.FORWARD, 1000)
        spin(w, 12.0, 1.0)
        w.set_bridge(mode, 0)
        t = 0.0
        while w.omega_rad_s > 1.0 and t < 10.0:
            spin(w, 12.0, 0.01)
            t += 0.01
        return t

    t_brake = stop_time(BridgeMode.BRAKE)
    t_coast = stop_time(BridgeMode.OFF)
    assert t_brake < 0.5 * t_coast


def test_off_means_no_armature_current() -> None:
    w = lifted_wheel()
    w.set_bridge(BridgeMode.FORWARD, 1000)
    spin(w, 12.0, 0.5)
    w.set_bridge(BridgeMode.OFF, 0)
    spin(w, 12.0, 0.01)
    assert w.current_a == 0.0
    assert w.omega_rad_s > 0.0


@pytest.mark.parametrize(("line_v", "drives"), [(9.9, False), (10.2, False), (10.4, True), (12.0, True)])
def test_bridge_outputs_need_the_motor_line_above_10_v(line_v: float, drives: bool) -> None:
    w = lifted_wheel()
    w.set_bridge(BridgeMode.FORWARD, 1000)
    spin(w, line_v, 0.02, locked=True)
    assert (w.current_a > 1.0) is drives
    assert w.bridge.undervoltage is not drives


def test_bridge_undervoltage_is_not_latched_and_has_hysteresis() -> None:
    w = lifted_wheel()
    w.set_bridge(BridgeMode.FORWARD, 1000)
    spin(w, 12.0, 0.02, locked=True)
    assert w.current_a > 1.0
    spin(w, 9.9, 0.001, locked=True)
    assert w.current_a == 0.0 and w.bridge.undervoltage and not w.alert
    spin(w, 10.1, 0.05, locked=True)       # inside the hysteresis: still off
    assert w.current_a == 0.0
    spin(w, 11.0, 0.005, locked=True)      # restart delay not yet over
    assert w.current_a == 0.0
    spin(w, 11.0, 0.01, locked=True)
    assert w.current_a > 1.0


def test_locked_wheel_trips_thermal_alert_within_seconds_and_it_latches() -> None:
    w = lifted_wheel()
    w.set_bridge(BridgeMode.FORWARD, 1000)
    spin(w, 12.0, 0.5, locked=True)
    assert not w.alert
    t = 0.5
    while not w.alert and t < 5.0:
        spin(w, 12.0, 0.01, locked=True)
        t += 0.01
    assert w.alert and w.bridge.alert_cause == ALERT_THERMAL
    assert 1.0 < t < 3.0
    assert w.current_a == 0.0
    assert not w.clear_alert()          # still hot
    w.set_bridge(BridgeMode.OFF, 0)
    spin(w, 12.0, 3.0, locked=True)
    assert w.alert                      # latched until cleared
    assert w.clear_alert()
    assert not w.alert


def test_rated_average_current_does_not_trip() -> None:
    b = BridgePair()
    for _ in range(30_000):
        b.update_protection(2 * 1.45, DT)  # 1.45 A per bridge for 30 s
    assert not b.alert


def test_reversing_at_full_speed_trips_overcurrent() -> None:
    w = lifted_wheel()
    w.set_bridge(BridgeMode.FORWARD, 1000)
    spin(w, 12.6, 1.0)
    w.set_bridge(BridgeMode.REVERSE, 1000)
    spin(w, 12.6, 0.005)
    assert w.bridge.alert_cause == ALERT_OVERCURRENT
    assert w.clear_alert()


# -- current sensor -------------------------------------------------------------------

@pytest.mark.parametrize("current_a", [-4.0, -1.0, 0.0, 0.5, 2.0, 4.5])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_acs712_reading_within_datasheet_accuracy(current_a: float, seed: int) -> None:
    w = lifted_wheel(seed)
    w.current_a = current_a
    codes = [w.read_current_adc() for _ in range(400)]
    measured = current_from_code(int(round(np.mean(codes) - 0.5)))
    # +-1.5 % total error, the part's zero offset (3 sigma of 2 mV), one ADC code
    tol = 0.015 * abs(current_a) + 3 * 0.002 / 0.185 + 0.0066
    assert measured == pytest.approx(current_a, abs=tol)


def test_acs712_noise_is_the_datasheets() -> None:
    w = lifted_wheel(offset_sigma_v=0.0, gain_error_max=0.0)
    w.current_a = 1.0
    volts = [w.acs712.output_v(1.0) for _ in range(4000)]
    assert np.std(volts) == pytest.approx(0.021 / 6, rel=0.1)
    assert np.mean(volts) == pytest.approx(2.5 + 0.185, abs=0.001)


@pytest.mark.parametrize(("volts", "code"), [(0.0, 0), (1.65, 2048), (3.3, 4095), (4.0, 4095), (-0.1, 0)])
def test_kinetis_adc_12_bit_3v3(volts: float, code: int) -> None:
    assert ADC_BITS == 12
    assert KinetisADC().convert(volts) == code


def test_adc_zero_current_is_mid_range_after_the_divider() -> None:
    assert KinetisADC().convert(2.5 * CURRENT_DIVIDER) == pytest.approx(2068, abs=2)


# -- encoder ------------------------------------------------------------------------

@pytest.mark.parametrize("revs", [1, 2, 10, -1, -3])
def test_encoder_counts_5760_per_revolution(revs: int) -> None:
    enc = QuadratureEncoder()
    assert COUNTS_PER_REV == 5760
    assert enc.count(revs * 2 * math.pi) == 5760 * revs


def test_encoder_counts_single_steps_and_direction() -> None:
    enc = QuadratureEncoder(phase=0.0)
    step = 2 * math.pi / 5760
    assert enc.count(0.5 * step) == 0
    assert enc.count(1.5 * step) == 1
    assert enc.count(-0.5 * step) == -1


def test_wheel_encoder_follows_the_integrated_rotation() -> None:
    w = lifted_wheel()
    w.set_bridge(BridgeMode.FORWARD, 600)
    spin(w, 12.0, 1.0)
    assert w.encoder_count() == pytest.approx(w.angle_rad / (2 * math.pi) * 5760, abs=1)
    assert w.encoder_count() > 5760
