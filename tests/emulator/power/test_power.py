"""Battery, cutoff comparator, rails, host switches and the AS1540."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from emulator.chips.as1540 import (
    AS1540,
    PD_POWER_DOWN,
    PD_REF_ON_ADC_ON,
    As1540Params,
    command_byte,
)
from emulator.clock import VirtualClock
from emulator.power.battery import Battery, cell_ocv_v, cell_soc
from emulator.power.cutoff import UndervoltageCutoff
from emulator.power.gpio import EmulatedGPIO
from emulator.power.rails import Power

sys.path.insert(0, str(Path(__file__).parent))
from fake_module import FakeModule  # noqa: E402

# -- battery ------------------------------------------------------------------------

def test_ocv_curve_spans_the_pack_range_and_inverts() -> None:
    assert 3 * cell_ocv_v(1.0) == pytest.approx(12.6)
    socs = np.linspace(0, 1, 51)
    v = [cell_ocv_v(s) for s in socs]
    assert all(b > a for a, b in zip(v, v[1:], strict=False))
    for s in socs:
        assert cell_soc(cell_ocv_v(s)) == pytest.approx(s, abs=1e-9)


@pytest.mark.parametrize("load_a", [1.0, 5.0, 20.0])
def test_terminal_voltage_sags_with_load(load_a: float) -> None:
    b = Battery(soc=0.9)
    ocv = b.ocv_v
    v = b.step(load_a, 0.001)
    assert v == pytest.approx(ocv - load_a * b.resistance_ohm, rel=1e-6)
    assert v < ocv


def test_discharge_lowers_the_charge_by_the_drawn_charge() -> None:
    b = Battery(soc=0.9)
    for _ in range(3600):
        b.step(4.4, 1.0)     # one hour at 1 C of the 4.4 Ah pair
    assert b.soc == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("volts", [12.6, 11.1, 9.6, 9.3, 8.0, 13.0])
def test_set_ocv_holds_exactly_even_outside_the_curve(volts: float) -> None:
    b = Battery()
    b.set_ocv(volts)
    assert b.ocv_v == pytest.approx(volts)
    b.step(0.001, 0.001)
    assert b.ocv_v == pytest.approx(volts, abs=1e-3)


# -- comparator -------------------------------------------------------------------

@pytest.mark.parametrize(
    ("sequence", "states"),
    [
        ([12.0, 9.31, 9.29, 9.5, 9.59, 9.6, 9.4], [True, True, False, False, False, True, True]),
        ([9.2, 9.0, 9.55, 9.7], [False, False, False, True]),
    ],
)
def test_cutoff_hysteresis(sequence: list[float], states: list[bool]) -> None:
    c = UndervoltageCutoff()
    out = []
    for v in sequence:
        c.update(v)
        out.append(c.on)
    assert out == states


def test_cutoff_rejects_inverted_thresholds() -> None:
    with pytest.raises(ValueError):
        UndervoltageCutoff(9.6, 9.3)


# -- rails ------------------------------------------------------------------------

def make_power(ocv_v: float = 11.5) -> tuple[VirtualClock, Power, dict[str, FakeModule]]:
    clock = VirtualClock()
    bat = Battery()
    bat.set_ocv(ocv_v)
    p = Power(bat, UndervoltageCutoff(initial_v=bat.terminal_v), EmulatedGPIO())
    mods = {"motor_logic_power": FakeModule(clock, 0x10, 0.05),
            "sensor_power": FakeModule(clock, 0x11, 0.2)}
    for rail, m in mods.items():
        p.attach(rail, m)
    p.start()
    return clock, p, mods


def test_rails_power_modules_at_start_with_power_on_cause() -> None:
    _, p, mods = make_power()
    assert all(m.causes == [1] for m in mods.values())
    assert p.motor_supply_v() == pytest.approx(p.pack_v)


@pytest.mark.parametrize("switch", ["sensor_power", "motor_logic_power"])
def test_host_switch_cycles_one_module_with_cause_1(switch: str) -> None:
    _, p, mods = make_power()
    p.gpio.set(switch, False)
    assert mods[switch].ready_at_ns is None
    other = next(m for r, m in mods.items() if r != switch)
    assert other.ready_at_ns is not None
    p.gpio.set(switch, True)
    assert mods[switch].causes == [1, 1]
    assert other.causes == [1]


def test_motor_switch_cuts_the_motor_line() -> None:
    _, p, _ = make_power()
    p.gpio.set("motor_power", False)
    assert p.motor_supply_v() == 0.0
    p.gpio.set("motor_power", True)
    assert p.motor_supply_v() > 11.0


def test_load_current_follows_the_rails_and_the_currents() -> None:
    _, p, _ = make_power()
    on = p.aux_current_a + p.logic_base_current_a + p.module_current_a["sensor_power"]
    on += p.module_current_a["motor_logic_power"]
    assert p.load_current_a() == on
    p.gpio.set("sensor_power", False)
    assert p.load_current_a() == pytest.approx(on - p.module_current_a["sensor_power"])
    p.aux_current_a = 0.5
    p.set_module_current("motor_logic_power", 0.25)
    assert p.load_current_a() == pytest.approx(0.5 + p.logic_base_current_a + 0.25)
    with pytest.raises(TypeError):
        p.module_current_a["sensor_power"] = 1.0  # type: ignore[index]
    p.set_battery_voltage(9.0)  # cut off: only the auxiliary line draws
    assert not p.cutoff.on
    assert p.load_current_a() == 0.5


def test_cutoff_and_recovery_give_cause_2() -> None:
    _, p, mods = make_power()
    p.set_battery_voltage(9.2)
    assert all(m.ready_at_ns is None for m in mods.values())
    assert p.logic_line_v == 0.0 and p.motor_supply_v() == 0.0
    p.set_battery_voltage(9.5)
    assert all(m.ready_at_ns is None for m in mods.values())
    p.set_battery_voltage(9.6)
    assert all(m.causes == [1, 2] for m in mods.values())


def test_switched_off_module_comes_back_with_cause_1_after_a_cutoff() -> None:
    _, p, mods = make_power()
    p.gpio.set("sensor_power", False)
    p.set_battery_voltage(9.0)
    p.set_battery_voltage(10.0)
    assert mods["sensor_power"].causes == [1]
    p.gpio.set("sensor_power", True)
    assert mods["sensor_power"].causes == [1, 1]
    assert mods["motor_logic_power"].causes == [1, 2]


def test_loaded_pack_near_the_threshold_switches_once() -> None:
    # OCV 9.45 V: with 4 A of motor load the terminal dips below 9.3 V; after the cut
    # the load is gone and the pack recovers to ~9.45 V, inside the hysteresis band
    _, p, mods = make_power()
    p.set_battery_voltage(9.45)     # discharged while running: still on
    assert p.cutoff.on
    for _ in range(2000):
        p.step(4.0 if p.rail_on["motor_power"] else 0.0, 0.001)
    assert p.cutoff.transitions == 1
    assert not p.cutoff.on
    assert 9.3 < p.pack_v < 9.6
    assert mods["motor_logic_power"].causes == [1]


# -- AS1540 -----------------------------------------------------------------------

def make_adc(inputs: tuple[float, float, float, float], noise: float = 0.0) -> AS1540:
    return AS1540(lambda: inputs, np.random.default_rng(0), As1540Params(noise_lsb=noise))


def read_code(adc: AS1540, cmd: int) -> int:
    adc.i2c_write(bytes([cmd]))
    assert adc.i2c_address(read=True)
    hi, lo = adc.i2c_read(2)
    assert hi & 0xF0 == 0
    return (hi << 8) | lo


@pytest.mark.parametrize(
    ("channel", "cmd"), [(0, 0x8C), (1, 0xCC), (2, 0x9C), (3, 0xDC)],
)
def test_as1540_channel_codes_and_dividers(channel: int, cmd: int) -> None:
    pack = 11.1
    inputs = (pack / 3, 2 * pack / 3, pack, pack)
    assert command_byte(channel, PD_REF_ON_ADC_ON) == cmd
    code = read_code(make_adc(inputs), cmd)
    divider = (2, 4, 6, 6)[channel]
    assert code == int(inputs[channel] / divider / 2.5 * 4096)
    assert AS1540.code_to_input_v(code, channel) == pytest.approx(inputs[channel], abs=0.01)


def test_as1540_reference_off_reads_full_scale() -> None:
    assert read_code(make_adc((1, 1, 1, 1)), command_byte(2, PD_POWER_DOWN)) == 0x0FFF


def test_as1540_long_read_repeats_the_result() -> None:
    adc = make_adc((3.7, 7.4, 11.1, 11.1))
    adc.i2c_write(bytes([command_byte(2)]))
    adc.i2c_address(read=True)
    data = adc.i2c_read(6)
    assert data[0:2] == data[2:4] == data[4:6]


@pytest.mark.parametrize("socs", [
    [0.95, 0.91, 0.5, 0.02, 0.73, 0.999, 0.001],  # jumps across segments both ways
    [0.9, 0.9, 0.8, 0.1, 0.0, 1.0, 0.45],          # on the table's points and its ends
])
def test_battery_step_follows_the_ocv_curve_from_its_last_segment(socs: list[float]) -> None:
    # step() looks the curve up from the segment it used last: the same voltage as cell_ocv_v
    b = Battery(soc=0.9, cells=3, packs=1, pack_capacity_ah=1.0, pack_resistance_ohm=0.0,
                wiring_resistance_ohm=0.0)
    for soc in socs:
        b.soc = soc + 1e-12 if soc < 1.0 else soc  # the step's tiny draw lands it on soc
        b.step(1e-12 * b.capacity_as, 1.0)
        assert b.ocv_v == 3 * cell_ocv_v(b.soc)
