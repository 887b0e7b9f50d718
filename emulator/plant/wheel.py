"""One wheel as the motor-controller MCU and the world see it (implements WheelIO).

Bridge pair + gearmotor + ACS712 into the MCU ADC + AS5306 encoder + the wheel's own
effective rolling diameter. The world (emulator/world/body.py) applies the tyre force
and integrates ``omega_rad_s``; this class computes the drive torque from the bridge
state and the motor line voltage.

Sign convention (A): every wheel's "forward" drives the robot forward (+x); the
mirror-image mounting of the left and right motors is taken as wired out, except
for the motors' CW/CCW asymmetry: the GearMotor knows which shaft direction its
wheel's forward is (``forward_shaft_cw``) and hands the wheel its constants per
wheel direction (``GearMotor.fwd`` / ``bwd``).
"""

from __future__ import annotations

from typing import Final

import numpy as np

from emulator.interfaces import BridgeMode, WheelIO
from emulator.plant.acs712 import ACS712
from emulator.plant.adc import CURRENT_DIVIDER, KinetisADC
from emulator.plant.encoder import QuadratureEncoder
from emulator.plant.hbridge import ALERT_NONE, BridgePair
from emulator.plant.motor import GearMotor

WHEEL_INERTIA_KG_M2 = 1.8e-4  # (A) 0.1 kg of a 120 mm wheel as a disc, 0.5 m r^2

_FORWARD: Final = BridgeMode.FORWARD
_REVERSE: Final = BridgeMode.REVERSE
_OFF: Final = BridgeMode.OFF
_BRAKE: Final = BridgeMode.BRAKE


class Wheel(WheelIO):
    __slots__ = ("name", "motor", "bridge", "acs712", "adc", "encoder", "radius_m",
                 "diameter_m", "inertia_kg_m2", "omega_rad_s", "angle_rad", "current_a",
                 "torque_nm", "battery_current_a", "motor_v", "locked", "grip")

    def __init__(
        self,
        name: str,
        diameter_m: float,
        motor: GearMotor,
        bridge: BridgePair,
        acs712: ACS712,
        adc: KinetisADC,
        encoder: QuadratureEncoder,
        wheel_inertia_kg_m2: float = WHEEL_INERTIA_KG_M2,
    ) -> None:
        self.name = name
        self.motor = motor
        self.bridge = bridge
        self.acs712 = acs712
        self.adc = adc
        self.encoder = encoder
        self.diameter_m = diameter_m
        self.radius_m = diameter_m / 2.0
        self.inertia_kg_m2 = wheel_inertia_kg_m2 + motor.reflected_inertia_kg_m2
        self.omega_rad_s = 0.0
        self.angle_rad = 0.0
        self.current_a = 0.0
        self.torque_nm = 0.0
        self.battery_current_a = 0.0
        self.motor_v = 0.0
        # fault injection: a jammed wheel, and the tyre's grip as a fraction of normal
        self.locked = False
        self.grip = 1.0

    # -- WheelIO -----------------------------------------------------------------
    def set_bridge(self, mode: BridgeMode, duty_permille: int) -> None:
        self.bridge.set_inputs(mode, duty_permille)

    @property
    def alert(self) -> bool:
        return self.bridge.alert_cause != ALERT_NONE

    def clear_alert(self) -> bool:
        return self.bridge.clear_alert()

    def read_current_adc(self) -> int:
        return self.adc.convert(self.acs712.output_v(self.current_a) * CURRENT_DIVIDER)

    def encoder_count(self) -> int:
        return self.encoder.count(self.angle_rad)

    # -- plant side --------------------------------------------------------------
    @property
    def speed_mm_s(self) -> float:
        """True tread speed (not ground speed)."""
        return self.omega_rad_s * self.radius_m * 1000.0

    def update_drive(self, line_v: float, dt_s: float) -> None:
        """Bridge output -> armature current -> output torque, and protections, for one step."""
        b = self.bridge
        m = self.motor
        omega = self.omega_rad_s
        mode = b.mode
        # update_supply only acts while locked out or below the threshold: the physics
        # step runs this 4000 times a simulated second, so the usual case skips the call
        locked = b.update_supply(line_v, dt_s) if b.undervoltage or line_v < b.uvlo_v else False
        if locked or b.alert_cause != ALERT_NONE or mode == _OFF:
            # outputs high impedance: no armature current (body diodes ignored)
            ke, kt, fr = m.fwd if omega >= 0.0 else m.bwd
            i = 0.0
            self.battery_current_a = 0.0
            self.motor_v = ke * omega
        else:
            if mode == _FORWARD:
                v = b.duty * line_v
            elif mode == _REVERSE:
                v = -b.duty * line_v
            else:  # BRAKE: terminals shorted through the low sides
                v = 0.0
            # the motor's constants for its shaft direction (GearMotor.constants inlined):
            # the way it turns, at rest the way it is driven
            ke, kt, fr = m.fwd if omega > 0.0 or (omega == 0.0 and v >= 0.0) else m.bwd
            i = (v - ke * omega) / (m.r_ohm + b.series_r_ohm)
            self.motor_v = v
            self.battery_current_a = v * i / line_v if line_v > 0.0 else 0.0
        self.current_a = i
        # GearMotor.wheel_torque_nm inlined (same arithmetic): four wheels every physics step
        x = omega / m.omega_eps_wheel
        if x > 1.0:
            x = 1.0
        elif x < -1.0:
            x = -1.0
        self.torque_nm = kt * i - fr * x
        b.update_protection(i, dt_s)


def make_wheel(
    name: str,
    diameter_m: float,
    motor: GearMotor,
    bridge: BridgePair,
    rng: np.random.Generator,
    *,
    acs712_kwargs: dict[str, float] | None = None,
    adc: KinetisADC | None = None,
    counts_per_rev: int = 5760,
    wheel_inertia_kg_m2: float = WHEEL_INERTIA_KG_M2,
) -> Wheel:
    sensor = ACS712(rng, **(acs712_kwargs or {}))
    enc = QuadratureEncoder(counts_per_rev, phase=float(rng.uniform(0.0, 1.0)))
    return Wheel(name, diameter_m, motor, bridge, sensor, adc or KinetisADC(), enc,
                 wheel_inertia_kg_m2)
