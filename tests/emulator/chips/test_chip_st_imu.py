"""LIS3DH and L3GD20 at register level: identity, reset values, auto-increment, formats, scales."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from emulator.chips.l3gd20 import L3GD20
from emulator.chips.lis3dh import LIS3DH
from emulator.sensors.params import InertialParams, L3GD20Params, LIS3DHParams

from .conftest import G, Rig, s16le

A_ADDR = 0x18
G_ADDR = 0x6A


def make_lis(rig: Rig, params: InertialParams | None = None) -> LIS3DH:
    chip = LIS3DH(rig.clock, rig.truth, params or InertialParams.ideal(), rig.rng)
    rig.bus.attach(A_ADDR, chip)
    return chip


def make_l3g(rig: Rig, params: InertialParams | None = None) -> L3GD20:
    chip = L3GD20(rig.clock, rig.truth, params or InertialParams.ideal(), rig.rng)
    rig.bus.attach(G_ADDR, chip)
    return chip


@pytest.mark.parametrize("reg, value", [
    (0x0F, 0x33), (0x20, 0x07), (0x21, 0x00), (0x23, 0x00), (0x24, 0x00), (0x27, 0x00), (0x2F, 0x20),
])
def test_lis3dh_identity_and_reset_values(rig: Rig, reg: int, value: int) -> None:
    make_lis(rig)
    assert rig.read(A_ADDR, reg, 1)[0] == value


@pytest.mark.parametrize("reg, value", [(0x0F, 0xD4), (0x20, 0x07), (0x23, 0x00), (0x27, 0x00)])
def test_l3gd20_identity_and_reset_values(rig: Rig, reg: int, value: int) -> None:
    make_l3g(rig)
    assert rig.read(G_ADDR, reg, 1)[0] == value


@pytest.mark.parametrize("make, addr", [(make_lis, A_ADDR), (make_l3g, G_ADDR)])
def test_st_auto_increment_only_with_bit7(rig: Rig, make: Callable[[Rig], object], addr: int) -> None:
    make(rig)
    rig.write(addr, 0xA0, 0x11, 0x22, 0x33, 0x44)     # bit 7: CTRL_REG1..4 in one burst
    assert rig.read(addr, 0xA0, 4) == bytes((0x11, 0x22, 0x33, 0x44))
    assert rig.read(addr, 0x20, 3) == bytes((0x11, 0x11, 0x11))  # no bit 7: same register
    rig.write(addr, 0x21, 0x55, 0x66)                 # no bit 7: both bytes land in CTRL_REG2
    assert rig.read(addr, 0xA1, 2) == bytes((0x66, 0x33))


def configure_lis(rig: Rig, fs_code: int, hr: bool = True, lp: bool = False, odr_code: int = 5) -> None:
    ctrl1 = (odr_code << 4) | (0x08 if lp else 0) | 0x07
    rig.write(A_ADDR, 0xA0, ctrl1, 0, 0, (fs_code << 4) | (0x08 if hr else 0))


@pytest.mark.parametrize("fs_code, fs_g, mg_per_digit", [(0, 2, 1), (1, 4, 2), (2, 8, 4), (3, 16, 12)])
def test_lis3dh_full_scale_changes_counts(rig: Rig, fs_code: int, fs_g: int, mg_per_digit: int) -> None:
    make_lis(rig)
    rig.truth.force = (0.5 * G, -0.25 * G, G)
    configure_lis(rig, fs_code)
    rig.clock.sleep(0.011)
    d = rig.read(A_ADDR, 0xA8, 6)
    counts = [s16le(d, i) >> 4 for i in (0, 2, 4)]   # left-justified 12-bit
    assert counts == [round(500 / mg_per_digit), round(-250 / mg_per_digit), round(1000 / mg_per_digit)]
    assert d[0] & 0x0F == 0                           # the 4 unused low bits are zero


@pytest.mark.parametrize("hr, lp, bits, mg", [(True, False, 12, 1.0), (False, False, 10, 4.0), (False, True, 8, 16.0)])
def test_lis3dh_resolution_modes_left_justified(rig: Rig, hr: bool, lp: bool, bits: int, mg: float) -> None:
    make_lis(rig)
    configure_lis(rig, 0, hr=hr, lp=lp)
    rig.clock.sleep(0.011)
    z = s16le(rig.read(A_ADDR, 0xAC, 2), 0)
    assert z & ((1 << (16 - bits)) - 1) == 0
    assert z >> (16 - bits) == math.floor(1000 / mg + 0.5)


def test_lis3dh_little_endian_twos_complement_and_saturation(rig: Rig) -> None:
    make_lis(rig)
    rig.truth.force = (-1.0 * G, 3.0 * G, 0.0)
    configure_lis(rig, 0)
    rig.clock.sleep(0.011)
    d = rig.read(A_ADDR, 0xA8, 4)
    assert d[0:2] == (((-1000) << 4) & 0xFFFF).to_bytes(2, "little")
    assert s16le(d, 2) == 2047 << 4                    # 3 g saturates at +2 g full scale


def test_lis3dh_data_ready_follows_odr(rig: Rig) -> None:
    make_lis(rig)
    configure_lis(rig, 0, odr_code=5)  # 100 Hz
    rig.clock.sleep(0.005)
    assert rig.read(A_ADDR, 0x27, 1)[0] & 0x08 == 0    # first sample at 10 ms
    rig.clock.sleep(0.006)
    assert rig.read(A_ADDR, 0x27, 1)[0] & 0x08
    rig.read(A_ADDR, 0xA8, 6)
    assert rig.read(A_ADDR, 0x27, 1)[0] == 0            # read: no new data
    rig.clock.sleep(0.025)
    st = rig.read(A_ADDR, 0x27, 1)[0]
    assert st & 0x08 and st & 0x80                      # new data and overrun (two unread)


def test_lis3dh_power_down_gives_no_data(rig: Rig) -> None:
    make_lis(rig)
    rig.write(A_ADDR, 0x20, 0x07)                       # ODR 0: power down
    rig.clock.sleep(0.1)
    assert rig.read(A_ADDR, 0x27, 1)[0] == 0


@pytest.mark.parametrize("fs_code, mdps", [(0, 8.75), (1, 17.5), (2, 70.0)])
def test_l3gd20_full_scale_changes_counts(rig: Rig, fs_code: int, mdps: float) -> None:
    make_l3g(rig)
    rig.truth.rate = tuple(math.radians(v) for v in (100.0, -50.0, 10.0))  # type: ignore[assignment]
    rig.write(G_ADDR, 0xA0, 0x0F, 0, 0, fs_code << 4)
    rig.clock.sleep(0.011)
    d = rig.read(G_ADDR, 0xA7, 7)
    assert d[0] & 0x08
    counts = [s16le(d, i) for i in (1, 3, 5)]
    assert counts == [math.floor(v / (mdps / 1000) + 0.5) for v in (100.0, -50.0, 10.0)]


def test_l3gd20_big_endian_option_and_axis_enables(rig: Rig) -> None:
    make_l3g(rig)
    rig.truth.rate = (math.radians(1.0), math.radians(2.0), math.radians(3.0))
    rig.write(G_ADDR, 0xA0, 0x0F & ~0x02, 0, 0, 0x40)  # X disabled (Zen b2, Xen b1, Yen b0), BLE
    rig.clock.sleep(0.011)
    d = rig.read(G_ADDR, 0xA8, 6)
    assert int.from_bytes(d[0:2], "big", signed=True) == 0
    assert int.from_bytes(d[2:4], "big", signed=True) == round(2.0 / 0.00875)
    assert int.from_bytes(d[4:6], "big", signed=True) == round(3.0 / 0.00875)


def test_l3gd20_runs_at_95_hz_and_only_in_normal_mode(rig: Rig) -> None:
    chip = make_l3g(rig)
    rig.clock.sleep(0.1)
    assert rig.read(G_ADDR, 0x27, 1)[0] == 0            # reset: power down
    rig.write(G_ADDR, 0x20, 0x0F)
    assert chip.odr_hz == 95.0
    rig.clock.sleep(0.0104)
    assert rig.read(G_ADDR, 0x27, 1)[0] & 0x08 == 0     # 10.5 ms period
    rig.clock.sleep(0.0003)
    assert rig.read(G_ADDR, 0x27, 1)[0] & 0x08


def test_gyro_noise_and_bias_from_the_model(rig: Rig) -> None:
    """Defaults produce a turn-on bias and noise of the documented size, not zeros."""
    make_l3g(rig, L3GD20Params(bias_sigma=0.0, bias_instability=0.0, bias_tempco_sigma=0.0))
    rig.write(G_ADDR, 0x20, 0x0F)
    zs = []
    for _ in range(2000):
        rig.clock.sleep(1 / 95)
        zs.append(s16le(rig.read(G_ADDR, 0xAC, 2), 0) * 0.00875)
    mean = sum(zs) / len(zs)
    sd = math.sqrt(sum((z - mean) ** 2 for z in zs) / len(zs))
    expected = 0.03 * math.sqrt(95 / 2)
    assert abs(mean) < 0.05
    assert 0.85 * expected < sd < 1.15 * expected


def test_temperature_shifts_bias_by_tempco(rig: Rig) -> None:
    make_l3g(rig, InertialParams(bias_tempco=(0.0, 0.0, 0.04)))
    rig.write(G_ADDR, 0x20, 0x0F)
    rig.clock.sleep(0.011)
    z25 = s16le(rig.read(G_ADDR, 0xAC, 2), 0)
    rig.truth.temp = 50.0
    rig.clock.sleep(0.011)
    z50 = s16le(rig.read(G_ADDR, 0xAC, 2), 0)
    assert z25 == 0
    assert z50 == round(0.04 * 25 / 0.00875)


def test_same_seed_same_bytes() -> None:
    out = []
    for _ in range(2):
        rig = Rig()
        make_lis(rig, LIS3DHParams())
        configure_lis(rig, 0)
        for _ in range(5):
            rig.clock.sleep(0.01)
            out.append(rig.read(A_ADDR, 0xA8, 6))
    assert out[:5] == out[5:]
    assert len(set(out[:5])) > 1  # noise changes the samples


def test_reset_restores_power_on_state(rig: Rig) -> None:
    chip = make_lis(rig)
    configure_lis(rig, 2)
    chip.reset()
    assert rig.read(A_ADDR, 0xA0, 4) == bytes((0x07, 0, 0, 0))
