"""The values the module drivers return, sync and async alike (no I/O here)."""

from __future__ import annotations

from dataclasses import dataclass

from host.localization.calibration import gyro_dps_per_digit
from host.robot_constants import LIS3DH_LEFT_JUSTIFY, LIS3DH_MG_PER_DIGIT_12BIT
from protocol import DriveMode, ModuleId, ResetCause, value_name


@dataclass(frozen=True)
class ModuleStatus:
    uptime_ms: int
    reset_cause: int
    state: int
    faults: int
    rx_frames: int
    rx_errors: int

    @property
    def reset_cause_name(self) -> str:
        try:
            return ResetCause(self.reset_cause).text
        except ValueError:
            return f"unknown ({self.reset_cause})"


@dataclass(frozen=True)
class Identity:
    module: int
    protocol: int
    fw_major: int
    fw_minor: int
    capabilities: int

    @property
    def module_name(self) -> str:
        try:
            return ModuleId(self.module).module.title
        except ValueError:
            return f"unknown module 0x{self.module:02X}"


def gain_to_q88(gain: float) -> int:
    if not 0.0 <= gain < 256.0:
        raise ValueError(f"gain {gain!r} does not fit unsigned Q8.8 (0 <= gain < 256)")
    return int(round(gain * 256.0))


def q88_to_gain(raw: int) -> float:
    return raw / 256.0


@dataclass(frozen=True)
class PidGains:
    kp: float
    ki: float
    kd: float


@dataclass(frozen=True)
class DriveState:
    mode: int
    alert: int
    duties_permille: tuple[int, ...]
    motor_supply_mv: int

    @property
    def mode_name(self) -> str:
        return value_name(DriveMode, self.mode)


@dataclass(frozen=True)
class ImuConfig:
    accel_fs_g: int
    gyro_fs_dps: int
    odr_hz: int

    @property
    def accel_g_per_digit(self) -> float:
        return LIS3DH_MG_PER_DIGIT_12BIT[self.accel_fs_g] / LIS3DH_LEFT_JUSTIFY / 1000.0

    @property
    def gyro_dps_per_digit(self) -> float:
        return gyro_dps_per_digit(self.gyro_fs_dps)


@dataclass(frozen=True)
class RawImu:
    seq: int
    accel: tuple[int, int, int]
    gyro: tuple[int, int, int]
