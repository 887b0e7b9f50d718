"""The seams between the plant (physics) and the firmware/chip models.

The plant, the world and the power system derive from these bases; chips and firmware
depend only on them (an import-linter contract, docs/dev/contracts.md), so each side can be
built and tested against a small fake of the other. A fake derives from the base too: the
firmware checks that it does, and the compiled build calls the methods directly.
"""

from __future__ import annotations

from enum import IntEnum

from mypy_extensions import mypyc_attr


@mypyc_attr(allow_interpreted_subclasses=True)  # the tests' fakes, a user's own world
class Truth:
    """Ground truth the sensor chips measure, in the robot's body frame (x forward, y left, z up)."""

    def specific_force_mps2(self) -> tuple[float, float, float]:
        """Accelerometer truth: acceleration minus gravity, so +9.81 on z at rest."""
        raise NotImplementedError

    def angular_rate_rad_s(self) -> tuple[float, float, float]:
        raise NotImplementedError

    def magnetic_field_gauss(self) -> tuple[float, float, float]:
        raise NotImplementedError

    def temperature_c(self) -> float:
        """Board (ambient) temperature."""
        raise NotImplementedError

    def probe_temperature_c(self) -> float:
        """Temperature at the external probe."""
        raise NotImplementedError

    def proximity_target(self, sensor_index: int) -> tuple[float, float]:
        """(distance_m, angle_rad) from proximity sensor ``sensor_index`` (0..11, protocol
        order) to the nearest surface along its field of view; distance is ``inf`` if none."""
        raise NotImplementedError

    def digital_proximity(self, index: int) -> float:
        """Distance in m ahead of Sharp detector ``index`` (0 left, 1 right front); inf if none."""
        raise NotImplementedError


class BridgeMode(IntEnum):
    """TB6569FG input combinations (IN1, IN2): hardware.md section 3."""

    OFF = 0      # (0,0) outputs high impedance: coast
    FORWARD = 1  # (1,0)
    REVERSE = 2  # (0,1)
    BRAKE = 3    # (1,1) short brake


@mypyc_attr(allow_interpreted_subclasses=True)
class WheelIO:
    """What the motor-controller MCU reaches of one wheel: its bridge pair, ADC channel, encoder."""

    def set_bridge(self, mode: BridgeMode, duty_permille: int) -> None:
        """Bridge inputs and PWM duty 0..1000 (ignored in OFF and BRAKE)."""
        raise NotImplementedError

    @property
    def alert(self) -> bool:
        """The bridge pair's ALERT line (latched protection tripped)."""
        raise NotImplementedError

    def clear_alert(self) -> bool:
        """Try to release the latch; False if the cause (overtemperature, ...) persists."""
        raise NotImplementedError

    def read_current_adc(self) -> int:
        """The MCU ADC's raw code of this wheel's ACS712 output."""
        raise NotImplementedError

    def encoder_count(self) -> int:
        """The MCU's quadrature counter (unbounded int; firmware wraps it as it needs)."""
        raise NotImplementedError


@mypyc_attr(allow_interpreted_subclasses=True)
class MotorSupply:
    def motor_supply_v(self) -> float:
        """Voltage on the motor line as the MCU's divider sees it (0 when switched off)."""
        raise NotImplementedError
