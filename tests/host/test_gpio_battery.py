from __future__ import annotations

import sys

import pytest

from host.drivers.battery import BatteryMonitor, code_from_bytes, command_byte
from host.drivers.power import PowerControl
from host.gpio import GpiodPowerSwitches, GpioUnavailable, MemoryPowerSwitches, adapt_power_switches
from host.link import NoAcknowledge


@pytest.mark.parametrize(("channel", "byte"), [(0, 0x8C), (1, 0xCC), (2, 0x9C), (3, 0xDC)])
def test_as1540_command_byte(channel: int, byte: int) -> None:
    # SD=1, C2 C1 C0 per the ADS7828 scheme, PD1 PD0 = 11
    assert command_byte(channel) == byte


@pytest.mark.parametrize(("hi", "lo", "code"), [(0x0F, 0xFF, 4095), (0x00, 0x00, 0), (0xF8, 0x01, 0x801)])
def test_as1540_code(hi: int, lo: int, code: int) -> None:
    assert code_from_bytes(hi, lo) == code


def test_bad_channel() -> None:
    with pytest.raises(ValueError):
        command_byte(4)


class _FakeAdcBus:
    """Answers each conversion with a fixed code per channel."""

    CODES = {0x8C: 3277, 0xCC: 3277, 0x9C: 3277, 0xDC: 0}

    def __init__(self, present: bool = True) -> None:
        self.present = present

    def i2c_rdwr(self, *msgs) -> None:  # type: ignore[no-untyped-def]
        import ctypes
        import errno

        if not self.present:
            raise OSError(errno.EREMOTEIO, "Remote I/O error")
        w, r = msgs
        code = self.CODES[bytes(w)[0]]
        ctypes.memmove(r.buf, bytes((code >> 8, code & 0xFF)), 2)

    def close(self) -> None:
        pass


def test_battery_cells_from_dividers() -> None:
    r = BatteryMonitor(_FakeAdcBus()).read()
    lsb = 2.5 / 4096
    tap1, tap2, pack = 3277 * lsb * 2, 3277 * lsb * 4, 3277 * lsb * 6
    assert r.cells_v == pytest.approx((tap1, tap2 - tap1, pack - tap2))
    assert r.pack_v == pytest.approx(pack)
    assert not r.logic_on


def test_battery_absent() -> None:
    with pytest.raises(NoAcknowledge, match="0x48"):
        BatteryMonitor(_FakeAdcBus(present=False)).read()


def test_memory_switches_and_power_up() -> None:
    sw = MemoryPowerSwitches(initial=False)

    class Clock:
        t = 0.0

        def now(self) -> float:
            return self.t

        def sleep(self, dt: float) -> None:
            self.t += dt

    clock = Clock()
    pc = PowerControl(sw, clock)
    pc.power_up()
    assert pc.state() == {"sensor_power": True, "motor_logic_power": True, "motor_power": True}
    assert clock.t >= 0.2  # waited the sensor module's boot
    with pytest.raises(ValueError, match="unknown power switch"):
        sw.set("lamp", True)


def test_gpiod_absent_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "gpiod", None)  # import gpiod -> ImportError
    with pytest.raises(GpioUnavailable, match="not installed"):
        GpiodPowerSwitches()


def test_adapter_for_outside_gpio_objects() -> None:
    class Attr:
        sensor_power = False

    a = adapt_power_switches(Attr())
    a.set("sensor_power", True)
    assert a.get("sensor_power") is True
