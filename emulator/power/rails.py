"""Module supply rails and the power module as a whole.

Rail = comparator output AND the host's switch (hardware.md section 2). A module is
anything with ``power_on(reset_cause)`` / ``power_off()``; the firmware base class
NACKs and forgets its state while off. A rail that comes back because the comparator
reconnected boots its modules with reset_cause 2 (undervoltage cutoff); back because
the host switched it on, with reset_cause 1 (power-on). protocol-v1.md section 4.

The motor line (``motor_power``) is the bridges' VM; ``motor_logic_power`` feeds the
motor controller MCU; ``sensor_power`` the sensor module. The AS1540 sits on the
auxiliary line, powered whenever the pack is connected, so it answers during a cutoff.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Protocol

from emulator.interfaces import MotorSupply
from emulator.power.battery import Battery
from emulator.power.cutoff import UndervoltageCutoff
from emulator.power.gpio import SWITCH_NAMES, EmulatedGPIO
from protocol import ResetCause

# Steady currents drawn from the pack (A): host computer and regulators on the logic
# line (Raspberry Pi model B ~0.6 A at 5 V through an ST1S10 buck at ~85 %), each
# module's board, and the auxiliary linear regulator.
LOGIC_BASE_CURRENT_A = 0.30
MODULE_CURRENT_A: dict[str, float] = {"sensor_power": 0.06, "motor_logic_power": 0.04, "motor_power": 0.0}
AUX_CURRENT_A = 0.002


class PoweredModule(Protocol):
    def power_on(self, reset_cause: int) -> None: ...

    def power_off(self) -> None: ...


class Power(MotorSupply):
    """Battery + cutoff + switches + rails. ``step()`` runs once per physics step."""

    def __init__(
        self,
        battery: Battery,
        cutoff: UndervoltageCutoff,
        gpio: EmulatedGPIO,
        *,
        logic_base_current_a: float = LOGIC_BASE_CURRENT_A,
        module_current_a: dict[str, float] | None = None,
        aux_current_a: float = AUX_CURRENT_A,
    ) -> None:
        self.battery = battery
        self.cutoff = cutoff
        self.gpio = gpio
        self._modules: dict[str, list[PoweredModule]] = {n: [] for n in SWITCH_NAMES}
        self._listeners: dict[str, list[Callable[[bool], None]]] = {n: [] for n in SWITCH_NAMES}
        self.rail_on: dict[str, bool] = dict.fromkeys(SWITCH_NAMES, False)
        self._motor_on = False  # rail_on["motor_power"], read every physics step
        # the steady load while the cutoff is on (aux + logic + the rails' modules, summed in
        # that order): it changes only with the rails and the currents, not per step
        self._steady_on_a = 0.0
        self._logic_base_current_a = logic_base_current_a
        self._module_current_a = dict(MODULE_CURRENT_A if module_current_a is None else module_current_a)
        self._aux_current_a = aux_current_a
        self._update_steady_load()
        self.motor_line_v = 0.0
        self.motor_current_a = 0.0
        cutoff.update(battery.terminal_v)
        gpio.add_listener(lambda _n, _on: self._update_rails(from_cutoff=False))

    # -- wiring ------------------------------------------------------------------
    def attach(self, rail: str, module: PoweredModule) -> None:
        """Power ``module`` from ``rail``; it is powered on at once if the rail is up."""
        if rail not in self._modules:
            raise ValueError(f"unknown rail {rail!r} (known: {', '.join(SWITCH_NAMES)})")
        self._modules[rail].append(module)
        if self.rail_on[rail]:
            module.power_on(ResetCause.POWER_ON)

    def on_rail_change(self, rail: str, fn: Callable[[bool], None]) -> None:
        self._listeners[rail].append(fn)

    def start(self) -> None:
        """Bring the rails up as the switches and the pack allow (emulator start)."""
        self._update_rails(from_cutoff=False)

    # -- the host/test side ------------------------------------------------------
    def set_battery_voltage(self, voltage_v: float) -> None:
        """Set the pack's open-circuit voltage now; the comparator reacts at once."""
        self.battery.set_ocv(voltage_v)
        self._evaluate()

    @property
    def pack_v(self) -> float:
        return self.battery.terminal_v

    @property
    def logic_line_v(self) -> float:
        return self.battery.terminal_v if self.cutoff.on else 0.0

    def motor_supply_v(self) -> float:
        """MotorSupply: the motor line as the MCU sees it (0 while switched off)."""
        return self.motor_line_v

    def as1540_inputs_v(self) -> tuple[float, float, float, float]:
        """Voltages at the AS1540's channel dividers' tops: cell 1 tap, cell 2 tap, pack,
        switched logic line (hardware.md section 2); the cells are balanced (A)."""
        v = self.battery.terminal_v
        cell = v / self.battery.cells
        return (cell, 2.0 * cell, v, self.logic_line_v)

    # -- steady currents (kept summed: the load is asked for every physics step) -----
    @property
    def logic_base_current_a(self) -> float:
        return self._logic_base_current_a

    @logic_base_current_a.setter
    def logic_base_current_a(self, value: float) -> None:
        self._logic_base_current_a = value
        self._update_steady_load()

    @property
    def aux_current_a(self) -> float:
        return self._aux_current_a

    @aux_current_a.setter
    def aux_current_a(self, value: float) -> None:
        self._aux_current_a = value
        self._update_steady_load()

    @property
    def module_current_a(self) -> Mapping[str, float]:
        """Each rail's module current (read-only: set one with ``set_module_current``)."""
        return MappingProxyType(self._module_current_a)

    def set_module_current(self, rail: str, current_a: float) -> None:
        self._module_current_a[rail] = current_a
        self._update_steady_load()

    def _update_steady_load(self) -> None:
        i = self._aux_current_a + self._logic_base_current_a
        for rail, on in self.rail_on.items():
            if on:
                i += self._module_current_a.get(rail, 0.0)
        self._steady_on_a = i
        self._motor_on = self.rail_on["motor_power"]

    # -- simulation ----------------------------------------------------------------
    def load_current_a(self) -> float:
        i = self._steady_on_a if self.cutoff.on else self._aux_current_a
        return i + self.motor_current_a

    def step(self, motor_current_a: float, dt_s: float) -> None:
        self.motor_current_a = motor_current_a if self._motor_on else 0.0
        self.battery.step(self.load_current_a(), dt_s)
        self._evaluate()

    def _evaluate(self) -> None:
        if self.cutoff.update(self.battery.terminal_v):
            if not self.cutoff.on:
                self.motor_current_a = 0.0
                # the load is gone at once: the terminal recovers before anything else reads it
                self.battery.step(self.load_current_a(), 0.0)
            self._update_rails(from_cutoff=True)
        self.motor_line_v = self.battery.terminal_v if self._motor_on else 0.0

    def _update_rails(self, *, from_cutoff: bool) -> None:
        cut_on = self.cutoff.on
        for rail in SWITCH_NAMES:
            on = cut_on and self.gpio.get(rail)
            if on == self.rail_on[rail]:
                continue
            self.rail_on[rail] = on
            self._update_steady_load()
            cause = ResetCause.UNDERVOLTAGE if from_cutoff else ResetCause.POWER_ON
            for m in self._modules[rail]:
                if on:
                    m.power_on(cause)
                else:
                    m.power_off()
            for fn in self._listeners[rail]:
                fn(on)
        self.motor_line_v = self.battery.terminal_v if self._motor_on else 0.0
