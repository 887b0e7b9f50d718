"""The seams between the plant (physics) and the firmware/chip models.

The plant implements these; chips and firmware depend only on them, so each
side can be built and tested against a small fake of the other.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Protocol


class Truth(Protocol):
    """Ground truth the sensor chips measure, in the robot's body frame (x forward, y left, z up)."""

    def specific_force_mps2(self) -> tuple[float, float, float]:
        """Accelerometer truth: acceleration minus gravity, so +9.81 on z at rest."""
        ...

    def angular_rate_rad_s(self) -> tuple[float, float, float]: ...

    def magnetic_field_gauss(self) -> tuple[float, float, float]: ...

    def temperature_c(self) -> float:
        """Board (ambient) temperature."""
        ...

    def probe_temperature_c(self) -> float:
        """Temperature at the external probe."""
        ...

    def proximity_target(self, sensor_index: int) -> tuple[float, float]:
        """(distance_m, angle_rad) from proximity sensor ``sensor_index`` (0..11, protocol
        order) to the nearest surface along its field of view; distance is ``inf`` if none."""
        ...

    def digital_proximity(self, index: int) -> float:
        """Distance in m ahead of Sharp detector ``index`` (0 left, 1 right front); inf if none."""
        ...


class BridgeMode(IntEnum):
    """TB6569FG input combinations (IN1, IN2): hardware.md section 3."""

    OFF = 0      # (0,0) outputs high impedance: coast
    FORWARD = 1  # (1,0)
    REVERSE = 2  # (0,1)
    BRAKE = 3    # (1,1) short brake


class WheelIO(Protocol):
    """What the motor-controller MCU reaches of one wheel: its bridge pair, ADC channel, encoder."""

    def set_bridge(self, mode: BridgeMode, duty_permille: int) -> None:
        """Bridge inputs and PWM duty 0..1000 (ignored in OFF and BRAKE)."""
        ...

    @property
    def alert(self) -> bool:
        """The bridge pair's ALERT line (latched protection tripped)."""
        ...

    def clear_alert(self) -> bool:
        """Try to release the latch; False if the cause (overtemperature, ...) persists."""
        ...

    def read_current_adc(self) -> int:
        """The MCU ADC's raw code of this wheel's ACS712 output."""
        ...

    def encoder_count(self) -> int:
        """The MCU's quadrature counter (unbounded int; firmware wraps it as it needs)."""
        ...


class MotorSupply(Protocol):
    def motor_supply_v(self) -> float:
        """Voltage on the motor line as the MCU's divider sees it (0 when switched off)."""
        ...
