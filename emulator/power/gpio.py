"""The host's power-switch GPIO outputs, emulated (hardware.md section 2: active high, A).

Same interface as host.gpio.PowerSwitches: ``set(name, on)`` / ``get(name)``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Final

SWITCH_NAMES: Final = ("sensor_power", "motor_logic_power", "motor_power")


class EmulatedGPIO:
    def __init__(self, initial: bool = True) -> None:
        self._state: dict[str, bool] = dict.fromkeys(SWITCH_NAMES, initial)
        self._listeners: list[Callable[[str, bool], None]] = []

    @staticmethod
    def _check(name: str) -> None:
        if name not in SWITCH_NAMES:
            raise ValueError(f"unknown power switch {name!r} (known: {', '.join(SWITCH_NAMES)})")

    def set(self, name: str, on: bool) -> None:
        self._check(name)
        on = bool(on)
        if self._state[name] != on:
            self._state[name] = on
            for fn in self._listeners:
                fn(name, on)

    def get(self, name: str) -> bool:
        self._check(name)
        return self._state[name]

    __getitem__ = get
    __setitem__ = set

    def add_listener(self, fn: Callable[[str, bool], None]) -> None:
        self._listeners.append(fn)

    def snapshot(self) -> dict[str, bool]:
        return dict(self._state)
