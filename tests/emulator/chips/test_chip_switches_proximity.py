"""MAX4562 command byte, the switched branches (wired-AND), VCNL4020, TMP421, GP2Y0D340K."""

from __future__ import annotations

import errno
import math

import pytest

from emulator.chips.branch_bus import BranchBus
from emulator.chips.gp2y0d340k import GP2Y0D340K
from emulator.chips.max4562 import MAX4562
from emulator.chips.tmp421 import TMP421, decode_temperature, encode_temperature
from emulator.chips.vcnl4020 import VCNL4020
from emulator.sensors.params import DigitalProximityParams, ProximityParams, TemperatureParams

from .conftest import Rig

QUIET = ProximityParams(noise_var=0.0, offset_sigma=0.0, offset_mean=0.0)


def make_branches(rig: Rig, params: ProximityParams = QUIET) -> tuple[list[MAX4562], list[VCNL4020]]:
    bb = BranchBus(rig.bus)
    switches = [MAX4562() for _ in range(4)]
    sensors = [VCNL4020(rig.clock, rig.truth, i, params, rig.rng) for i in range(12)]
    for j, sw in enumerate(switches):
        bb.add_switch(j, sw)
        rig.bus.attach(0x4C + j, sw)
    for i, s in enumerate(sensors):
        bb.add_device(i // 3, i % 3, 0x13, s)
    return switches, sensors


@pytest.mark.parametrize("byte, switches, mode", [
    (0x80 | 0x03, 0x03, 0), (0x80 | 0x3F, 0x3F, 0), (0xC0 | 0x15, 0x00, 0x15), (0x00 | 0x3F, 0x00, 0), (0x40 | 0x0F, 0x00, 0),
])
def test_max4562_command_byte(rig: Rig, byte: int, switches: int, mode: int) -> None:
    sw = MAX4562()
    rig.bus.attach(0x4C, sw)
    rig.bus.write(0x4C, bytes((byte,)))
    assert (sw.switches, sw.mode) == (switches, mode)


def test_max4562_is_write_only(rig: Rig) -> None:
    rig.bus.attach(0x4C, MAX4562())
    with pytest.raises(OSError) as e:
        rig.bus.read(0x4C, 1)
    assert e.value.errno == errno.EREMOTEIO


def test_no_branch_closed_nobody_answers(rig: Rig) -> None:
    make_branches(rig)
    with pytest.raises(OSError):
        rig.read(0x13, 0x81, 1)


@pytest.mark.parametrize("index", [0, 4, 11])
def test_one_branch_reaches_exactly_its_sensor(rig: Rig, index: int) -> None:
    switches, sensors = make_branches(rig)
    rig.bus.write(0x4C + index // 3, bytes((0x80 | (3 << 2 * (index % 3)),)))
    rig.write(0x13, 0x8A, 0x5A)
    assert [s.regs[0x8A] for s in sensors] == [0x5A if i == index else 0 for i in range(12)]
    assert rig.read(0x13, 0x81, 1) == b"\x21"


def test_half_closed_branch_is_not_connected(rig: Rig) -> None:
    make_branches(rig)
    rig.bus.write(0x4C, bytes((0x80 | 0x01,)))        # SCL only
    with pytest.raises(OSError):
        rig.read(0x13, 0x81, 1)


def test_two_populated_branches_give_wired_and(rig: Rig) -> None:
    switches, sensors = make_branches(rig)
    sensors[0].regs[0x8A] = 0b1100_1010
    sensors[1].regs[0x8A] = 0b1010_0110
    rig.bus.write(0x4C, bytes((0x80 | 0x0F,)))        # branches 0 and 1 of switch 0
    assert rig.read(0x13, 0x8A, 1)[0] == 0b1000_0010
    rig.write(0x13, 0x8B, 0x77)                        # both receive writes
    assert sensors[0].regs[0x8B] == sensors[1].regs[0x8B] == 0x77


def test_stuck_closed_branch_stays_on_the_bus(rig: Rig) -> None:
    switches, sensors = make_branches(rig)
    switches[2].stick_branch_closed(1)                 # sensor 7
    rig.bus.write(0x4E, bytes((0x80,)))                # "all open"
    sensors[7].regs[0x8A] = 0x0F
    assert rig.read(0x13, 0x8A, 1) == b"\x0f"
    sensors[0].regs[0x8A] = 0xF0
    rig.bus.write(0x4C, bytes((0x83,)))
    assert rig.read(0x13, 0x8A, 1) == b"\x00"          # 0xF0 AND 0x0F


@pytest.mark.parametrize("reg, value", [(0x80, 0x80), (0x81, 0x21), (0x82, 0x00), (0x83, 0x02), (0x84, 0x1D), (0x8F, 0x01)])
def test_vcnl4020_identity_and_reset_values(rig: Rig, reg: int, value: int) -> None:
    rig.bus.attach(0x13, VCNL4020(rig.clock, rig.truth, 0, QUIET, rig.rng))
    assert rig.read(0x13, reg, 1)[0] == value


def periodic_prox(rig: Rig, chip: VCNL4020, distance_m: float, angle: float = 0.0, led_code: int = 20) -> int:
    rig.truth.walls = [(distance_m, angle)] * 12
    rig.write(0x13, 0x82, 0x07, led_code)              # 250/s, LED current (auto-increment)
    rig.write(0x13, 0x80, 0x03)                        # self-timed proximity
    rig.clock.sleep(0.0045)
    d = rig.read(0x13, 0x80, 9)
    assert d[0] & 0xA0 == 0xA0                         # lock bit and proximity ready
    assert rig.read(0x13, 0x80, 1)[0] & 0x20 == 0      # result read clears ready
    return (d[7] << 8) | d[8]


@pytest.mark.parametrize("d_mm, expected", [(20, 2341), (50, 361), (100, 78)])
def test_vcnl4020_counts_follow_the_fit(rig: Rig, d_mm: int, expected: int) -> None:
    chip = VCNL4020(rig.clock, rig.truth, 0, QUIET, rig.rng)
    rig.bus.attach(0x13, chip)
    assert periodic_prox(rig, chip, d_mm / 1000) == expected   # 0.943 / d^2 - 16


def test_vcnl4020_angle_and_led_current_reduce_counts(rig: Rig) -> None:
    chip = VCNL4020(rig.clock, rig.truth, 0, QUIET, rig.rng)
    rig.bus.attach(0x13, chip)
    on_axis = periodic_prox(rig, chip, 0.05)
    assert periodic_prox(rig, chip, 0.05, angle=0.5) == round(0.943 * math.cos(0.62) / 0.0025 - 16)
    assert on_axis == 361
    assert periodic_prox(rig, chip, 0.05, led_code=10) == round((0.943 / 0.0025 - 16) / 2)
    assert periodic_prox(rig, chip, math.inf) == 0


def test_vcnl4020_status_bits_are_not_the_hosts(rig: Rig) -> None:
    rig.truth.walls = [(0.05, 0.0)] * 12
    rig.bus.attach(0x13, VCNL4020(rig.clock, rig.truth, 0, QUIET, rig.rng))
    rig.write(0x13, 0x82, 0x07)                        # 250 measurements/s
    rig.write(0x13, 0x80, 0x03)
    rig.clock.sleep(0.0045)
    rig.write(0x13, 0x80, 0x60 | 0x03)                 # writing b6/b5 changes nothing
    assert rig.read(0x13, 0x80, 1)[0] == 0xA3          # lock, proximity ready, self-timed prox
    rig.write(0x13, 0x80, 0x00)
    assert rig.read(0x13, 0x80, 1)[0] == 0xA0          # ready stays until the result is read


def test_vcnl4020_offset_and_noise_per_sensor(rig: Rig) -> None:
    p = ProximityParams()
    a, b = (VCNL4020(rig.clock, rig.truth, i, p, rig.rng) for i in range(2))
    assert a.offset != b.offset
    assert a.proximity_counts(math.inf, 0.0) == a.offset


def test_vcnl4020_ambient_light(rig: Rig) -> None:
    rig.truth.walls = [(math.inf, 0.0)] * 12
    rig.bus.attach(0x13, VCNL4020(rig.clock, rig.truth, 0, ProximityParams(ambient_lux=250.0, als_noise_frac=0.0), rig.rng))
    rig.write(0x13, 0x80, 0x05)                        # self-timed ALS
    rig.clock.sleep(0.51)                              # 2 /s by default
    d = rig.read(0x13, 0x80, 7)
    assert d[0] & 0x40
    assert (d[5] << 8) | d[6] == 1000                  # 0.25 lux per count


def test_vcnl4020_on_demand_measurement(rig: Rig) -> None:
    rig.truth.walls = [(0.05, 0.0)] * 12
    rig.bus.attach(0x13, VCNL4020(rig.clock, rig.truth, 0, QUIET, rig.rng))
    rig.write(0x13, 0x83, 20)
    rig.write(0x13, 0x80, 0x08)
    assert rig.read(0x13, 0x80, 1)[0] == 0x88          # busy: od bit still set
    rig.clock.sleep(0.001)
    d = rig.read(0x13, 0x80, 9)
    assert d[0] == 0xA0 and (d[7] << 8) | d[8] == 361


@pytest.mark.parametrize("t, ext, hi, lo", [(25.5, False, 0x19, 0x80), (-10.25, False, 0xF5, 0xC0), (0.0625, False, 0x00, 0x10), (150.0, True, 0xD6, 0x00)])
def test_tmp421_temperature_format(t: float, ext: bool, hi: int, lo: int) -> None:
    assert encode_temperature(t, ext) == (hi, lo)
    assert decode_temperature(hi, lo, ext) == pytest.approx(t)


def test_tmp421_identity_channels_and_open_probe(rig: Rig) -> None:
    quiet = TemperatureParams(noise_c=0.0)
    chip = TMP421(rig.clock, rig.truth, quiet, rig.rng)
    rig.bus.attach(0x2A, chip)
    assert rig.read(0x2A, 0xFE, 2) == b"\x55\x55"      # no auto-increment: same register
    assert rig.read(0x2A, 0xFF, 1) == b"\x21"
    rig.truth.temp, rig.truth.probe = 24.0, 31.5
    rig.clock.sleep(0.13)
    assert [rig.read(0x2A, r, 1)[0] for r in (0x00, 0x10, 0x01, 0x11)] == [24, 0x00, 31, 0x82]
    chip.params = TemperatureParams(probe_connected=False)
    rig.clock.sleep(0.13)
    assert rig.read(0x2A, 0x11, 1)[0] & 0x01


@pytest.mark.parametrize("distances, expected", [
    ([0.5, 0.39, 0.405, 0.415, 0.2, math.inf], [False, True, True, False, True, False]),
])
def test_gp2y0d340k_threshold_with_hysteresis(rig: Rig, distances: list[float], expected: list[bool]) -> None:
    s = GP2Y0D340K(rig.truth, 0, DigitalProximityParams())
    got = []
    for d in distances:
        rig.truth.sharp = [d, math.inf]
        got.append(s.detected())
    assert got == expected
    assert s.output_level() is True                    # nothing in range: pin high
