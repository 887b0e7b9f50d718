"""The four wheels in protocol order and their geometry on the chassis.

Wheel order (protocol-v1.md section 5): 0 left front, 1 left rear, 2 right front,
3 right rear. Body frame: x forward, y left, origin at the geometric centre.
Track 255 mm (hardware.md sec 1, the software's value); wheelbase 200 mm (A: not in
the thesis; chosen for a 120 mm wheel on a ~0.3 m chassis).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from emulator.params import param
from emulator.plant.acs712 import CurrentSensorParams
from emulator.plant.adc import McuAdcParams
from emulator.plant.encoder import EncoderParams
from emulator.plant.hbridge import BridgePair, HBridgeParams
from emulator.plant.motor import GearMotor, MotorParams
from emulator.plant.wheel import WHEEL_INERTIA_KG_M2, Wheel, make_wheel

WHEEL_NAMES = ("left_front", "left_rear", "right_front", "right_rear")
TRACK_M = 0.255                # hardware.md sec 1 (T)
WHEELBASE_M = 0.200            # (A)
NOMINAL_DIAMETER_M = 0.114     # hardware.md sec 1 (T): the software's mean value
# Measured effective diameters (hardware.md sec 1, T), in protocol order LF, LR, RF, RR.
MEASURED_DIAMETERS_MM: tuple[float, float, float, float] = (113.3, 114.1, 114.3, 114.3)
# Motor mounting (A): the four motors sit mirrored, output shafts pointing outwards, so
# rolling forward turns the left shafts CCW and the right shafts CW (seen facing the
# shaft); backward it swaps. Used for the motors' CW/CCW asymmetry (plant/motor.py).
FORWARD_SHAFT_CW = (False, False, True, True)


def wheel_positions_m(track_m: float, wheelbase_m: float) -> tuple[tuple[float, float], ...]:
    a = wheelbase_m / 2.0
    b = track_m / 2.0
    return ((a, b), (-a, b), (a, -b), (-a, -b))


class Drivetrain:
    """Computes every wheel's drive torque for one step from the motor line voltage."""

    def __init__(self, wheels: Sequence[Wheel], track_m: float = TRACK_M,
                 wheelbase_m: float = WHEELBASE_M) -> None:
        if len(wheels) != 4:
            raise ValueError("a drivetrain has four wheels")
        self.wheels: tuple[Wheel, ...] = tuple(wheels)
        self.positions_m = wheel_positions_m(track_m, wheelbase_m)
        self.track_m = track_m
        self.wheelbase_m = wheelbase_m
        self.battery_current_a = 0.0

    def update_drive(self, line_v: float, dt_s: float) -> float:
        """One step of all four wheels' electrics; returns the motor line's current."""
        total = 0.0
        for w in self.wheels:
            w.update_drive(line_v, dt_s)
            total += w.battery_current_a
        self.battery_current_a = total
        return total

    def release(self) -> None:
        """MCU unpowered: its bridge inputs fall to (0,0), outputs off."""
        from emulator.interfaces import BridgeMode

        for w in self.wheels:
            w.bridge.set_inputs(BridgeMode.OFF, 0)

    def motor_power_lost(self) -> None:
        for w in self.wheels:
            w.bridge.power_lost()


@dataclass
class WheelParams:
    """Wheels in protocol order: left front, left rear, right front, right rear."""

    diameters_mm: tuple[float, float, float, float] = param(
        MEASURED_DIAMETERS_MM, unit="mm", min=50.0, max=200.0,
        doc="true effective rolling diameters (T, measured); odometry assumes 114")
    inertia_kg_m2: float = param(WHEEL_INERTIA_KG_M2, unit="kg m^2", gt=0.0,
                                 doc="wheel's own inertia, without the motor (A)")


def make_wheels(wheels: WheelParams, motor: MotorParams, hbridge: HBridgeParams,
                current_sensor: CurrentSensorParams, adc: McuAdcParams, encoder: EncoderParams,
                rng: Callable[[str], np.random.Generator]) -> list[Wheel]:
    """The four wheels in protocol order, each with its motor (the unit's own asymmetry and
    mounting side), bridges and sensors; ``rng(f"wheel.{name}")``: each wheel's parts' draws."""
    return [make_wheel(name, wheels.diameters_mm[i] / 1000.0,
                       GearMotor(motor, k_cw_ccw=motor.k_cw_ccw[i],
                                 friction_cw_ccw=motor.friction_cw_ccw[i],
                                 forward_shaft_cw=FORWARD_SHAFT_CW[i]),
                       BridgePair(hbridge), rng(f"wheel.{name}"), current_sensor=current_sensor,
                       adc=adc, encoder=encoder, wheel_inertia_kg_m2=wheels.inertia_kg_m2)
            for i, name in enumerate(WHEEL_NAMES)]
