"""Power switches of the modules (hardware.md section 2): GPIO outputs, active high.

``PowerSwitches`` is the seam. Backends: ``MemoryPowerSwitches`` (tests),
``GpiodPowerSwitches`` (the robot, libgpiod imported only when constructed, so
machines without it run everything else) and ``adapt_power_switches`` for an
object handed in from outside (the emulated backend).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol

SWITCH_NAMES = ("sensor_power", "motor_logic_power", "motor_power")

DEFAULT_GPIO_LINES: dict[str, int] = {
    "sensor_power": 17,
    "motor_logic_power": 27,
    "motor_power": 22,
}
"""BCM line offsets on gpiochip0 (A: the thesis does not name the pins)."""


class PowerSwitches(Protocol):
    def set(self, name: str, on: bool) -> None: ...

    def get(self, name: str) -> bool: ...


def _check_name(name: str) -> None:
    if name not in SWITCH_NAMES:
        raise ValueError(f"unknown power switch {name!r} (known: {', '.join(SWITCH_NAMES)})")


class MemoryPowerSwitches:
    """Switches that only remember their state."""

    def __init__(self, initial: bool = True) -> None:
        self.state: dict[str, bool] = dict.fromkeys(SWITCH_NAMES, initial)

    def set(self, name: str, on: bool) -> None:
        _check_name(name)
        self.state[name] = bool(on)

    def get(self, name: str) -> bool:
        _check_name(name)
        return self.state[name]


class GpioUnavailable(RuntimeError):
    """libgpiod (python3-libgpiod / gpiod on PyPI) is not installed or the chip cannot be opened."""


class GpiodPowerSwitches:
    """libgpiod backend; supports the v2 (``request_lines``) and v1 (``Chip.get_line``) APIs."""

    def __init__(
        self,
        chip: str = "/dev/gpiochip0",
        lines: Mapping[str, int] | None = None,
        consumer: str = "robot-host",
        initial: bool = True,
    ) -> None:
        try:
            import gpiod
        except ImportError as exc:
            raise GpioUnavailable("libgpiod Python bindings (module 'gpiod') are not installed") from exc
        self._gpiod: Any = gpiod
        self._lines = dict(DEFAULT_GPIO_LINES if lines is None else lines)
        self._state: dict[str, bool] = dict.fromkeys(self._lines, initial)
        try:
            if hasattr(gpiod, "request_lines"):
                settings = {
                    off: gpiod.LineSettings(
                        direction=gpiod.line.Direction.OUTPUT,
                        output_value=gpiod.line.Value(int(initial)),
                    )
                    for off in self._lines.values()
                }
                self._request: Any = gpiod.request_lines(chip, consumer=consumer, config=settings)
                self._v2 = True
            else:
                c = gpiod.Chip(chip)
                self._handles = {}
                for name, off in self._lines.items():
                    line = c.get_line(off)
                    line.request(consumer=consumer, type=gpiod.LINE_REQ_DIR_OUT, default_vals=[int(initial)])
                    self._handles[name] = line
                self._v2 = False
        except OSError as exc:
            raise GpioUnavailable(f"cannot open GPIO chip {chip}: {exc}") from exc

    def set(self, name: str, on: bool) -> None:
        _check_name(name)
        if self._v2:
            self._request.set_value(self._lines[name], self._gpiod.line.Value(int(on)))
        else:
            self._handles[name].set_value(int(on))
        self._state[name] = bool(on)

    def get(self, name: str) -> bool:
        _check_name(name)
        return self._state[name]


class _AdaptedSwitches:
    def __init__(self, obj: Any) -> None:
        self._obj = obj

    def set(self, name: str, on: bool) -> None:
        _check_name(name)
        o = self._obj
        if hasattr(o, "set"):
            o.set(name, on)
        elif hasattr(o, "set_output"):
            o.set_output(name, on)
        else:
            setattr(o, name, bool(on))

    def get(self, name: str) -> bool:
        _check_name(name)
        o = self._obj
        if hasattr(o, "get"):
            return bool(o.get(name))
        if hasattr(o, "get_output"):
            return bool(o.get_output(name))
        return bool(getattr(o, name))


def adapt_power_switches(obj: Any) -> PowerSwitches:
    """Wrap a GPIO object from outside (``set/get``, ``set_output/get_output`` or attributes)."""
    if isinstance(obj, MemoryPowerSwitches | GpiodPowerSwitches):
        return obj
    return _AdaptedSwitches(obj)
