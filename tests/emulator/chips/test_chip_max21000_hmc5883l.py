"""MAX21000 (banked, big-endian, burst) and HMC5883L (X,Z,Y, -4096, pointer wrap) at register level."""

from __future__ import annotations

import math

import pytest

from emulator.chips.hmc5883l import HMC5883L
from emulator.chips.max21000 import MAX21000, odr_code_for
from emulator.sensors.params import InertialParams

from .conftest import Rig, s16be

M_ADDR = 0x58
H_ADDR = 0x1E


def make_max(rig: Rig) -> MAX21000:
    chip = MAX21000(rig.clock, rig.truth, InertialParams.ideal(), rig.rng)
    rig.bus.attach(M_ADDR, chip)
    return chip


def make_hmc(rig: Rig) -> HMC5883L:
    chip = HMC5883L(rig.clock, rig.truth, InertialParams.ideal(), rig.rng)
    rig.bus.attach(H_ADDR, chip)
    return chip


@pytest.mark.parametrize("reg, value", [(0x20, 0xB1), (0x21, 0x00), (0x22, 0x00), (0x00, 0x00), (0x02, 0x63)])
def test_max21000_identity_and_reset_values(rig: Rig, reg: int, value: int) -> None:
    make_max(rig)
    assert rig.read(M_ADDR, reg, 1)[0] == value


@pytest.mark.parametrize("fs_code, lsb_per_dps", [(0, 15), (1, 30), (2, 60), (3, 120)])
def test_max21000_big_endian_burst_and_full_scale(rig: Rig, fs_code: int, lsb_per_dps: int) -> None:
    make_max(rig)
    rig.truth.rate = (math.radians(100.0), math.radians(-20.0), math.radians(5.0))
    rig.write(M_ADDR, 0x00, (fs_code << 6) | (1 << 3) | 0x07, 0x00, odr_code_for(100))  # burst, no bit 7
    rig.clock.sleep(0.011)
    d = rig.read(M_ADDR, 0x22, 7)                 # status + X_H..Z_L in one burst
    assert d[0] & 0x03 == 0x01
    assert [s16be(d, i) for i in (1, 3, 5)] == [100 * lsb_per_dps, -20 * lsb_per_dps, 5 * lsb_per_dps]
    assert rig.read(M_ADDR, 0x22, 1)[0] == 0       # status is clear-on-read


def test_max21000_user_bank_hidden_when_another_bank_selected(rig: Rig) -> None:
    make_max(rig)
    rig.write(M_ADDR, 0x02, 0x31)
    rig.write(M_ADDR, 0x21, 0x01)
    assert rig.read(M_ADDR, 0x02, 1)[0] == 0x00
    rig.write(M_ADDR, 0x02, 0x77)                  # lands in the (unmodelled) bank 1
    assert rig.read(M_ADDR, 0x20, 1)[0] == 0xB1    # common bank always visible
    rig.write(M_ADDR, 0x21, 0x00)
    assert rig.read(M_ADDR, 0x02, 1)[0] == 0x31


def test_max21000_output_rate_register(rig: Rig) -> None:
    chip = make_max(rig)
    rig.write(M_ADDR, 0x00, (1 << 3) | 7, 0x00, odr_code_for(200))
    assert chip.odr_hz == pytest.approx(200.0)
    rig.clock.sleep(0.0049)
    assert rig.read(M_ADDR, 0x22, 1)[0] == 0
    rig.clock.sleep(0.0002)
    assert rig.read(M_ADDR, 0x22, 1)[0] == 1


@pytest.mark.parametrize("reg, value", [(0x00, 0x10), (0x01, 0x20), (0x02, 0x01), (0x0A, 0x48), (0x0B, 0x34), (0x0C, 0x33)])
def test_hmc5883l_identity_and_reset_values(rig: Rig, reg: int, value: int) -> None:
    make_hmc(rig)
    assert rig.read(H_ADDR, reg, 1)[0] == value


def start_continuous(rig: Rig, crb: int = 0x20) -> None:
    rig.write(H_ADDR, 0x00, 0x10, crb, 0x00)       # 15 Hz, gain, continuous; pointer ends at 0x03
    rig.clock.sleep(1 / 15 + 0.001)


def test_hmc5883l_order_is_x_z_y_big_endian(rig: Rig) -> None:
    make_hmc(rig)
    rig.truth.field = (0.1, -0.2, 0.3)
    start_continuous(rig)
    d = rig.bus.read(H_ADDR, 6)                      # the pointer was left at 0x03
    assert [s16be(d, i) for i in (0, 2, 4)] == [109, 327, -218]   # X, Z, Y at 1090 LSB/gauss


@pytest.mark.parametrize("gn, lsb", [(0, 1370), (1, 1090), (2, 820), (5, 390), (7, 230)])
def test_hmc5883l_gain_changes_counts(rig: Rig, gn: int, lsb: int) -> None:
    make_hmc(rig)
    rig.truth.field = (0.5, 0.0, 0.0)
    start_continuous(rig, gn << 5)
    assert s16be(rig.read(H_ADDR, 0x03, 2), 0) == math.floor(0.5 * lsb + 0.5)


def test_hmc5883l_overflow_reads_minus_4096_per_axis(rig: Rig) -> None:
    make_hmc(rig)
    rig.truth.field = (2.5, 0.1, 0.0)                # 2725 counts on x at 1090 LSB/gauss
    start_continuous(rig)
    d = rig.read(H_ADDR, 0x03, 6)
    assert s16be(d, 0) == -4096
    assert s16be(d, 4) == 109


def test_hmc5883l_pointer_wraps_from_data_end_to_data_start(rig: Rig) -> None:
    make_hmc(rig)
    start_continuous(rig)
    d = rig.read(H_ADDR, 0x03, 12)
    assert d[:6] == d[6:]
    assert rig.read(H_ADDR, 0x0A, 4) == b"H43\x10"    # 0x0C wraps to 0x00 (CRA)


def test_hmc5883l_ready_and_lock(rig: Rig) -> None:
    make_hmc(rig)
    start_continuous(rig)
    assert rig.read(H_ADDR, 0x09, 1)[0] == 0x01
    rig.read(H_ADDR, 0x03, 2)
    assert rig.read(H_ADDR, 0x09, 1)[0] == 0x03      # partly read: LOCK
    rig.read(H_ADDR, 0x05, 4)
    assert rig.read(H_ADDR, 0x09, 1)[0] == 0x00      # all six read: unlocked, not ready


def test_hmc5883l_single_measurement_then_idle(rig: Rig) -> None:
    make_hmc(rig)
    rig.write(H_ADDR, 0x02, 0x01)
    rig.clock.sleep(0.003)
    assert rig.read(H_ADDR, 0x09, 1)[0] == 0
    rig.clock.sleep(0.004)
    assert rig.read(H_ADDR, 0x09, 1)[0] == 0x01
    assert rig.read(H_ADDR, 0x02, 1)[0] & 0x03 == 0x03
