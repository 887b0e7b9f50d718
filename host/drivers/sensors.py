"""Sensor module (0x11) driver, and ``CalibratedImu``, the executor's ``Imu``."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import IntFlag
from typing import ClassVar

from host.drivers.base import ModuleDriver
from host.drivers.imu_seq import SeqWatch
from host.link import LinkError, ProtocolClient
from host.localization.calibration import GyroCalibration, calibrate_gyro, gyro_dps_per_digit
from host.motion.interfaces import ImuReading
from host.robot_constants import (
    DEFAULT_IMU_CONFIG,
    GYRO_CALIBRATION_SAMPLES,
    LIS3DH_LEFT_JUSTIFY,
    LIS3DH_MG_PER_DIGIT_12BIT,
)
from protocol import TEMPERATURE_ABSENT, ModuleId, SensorFault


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


class SensorModule(ModuleDriver):
    EXPECTED_MODULE_ID: ClassVar[int] = ModuleId.SENSOR
    FAULTS: ClassVar[type[IntFlag] | None] = SensorFault

    def __init__(self, client: ProtocolClient, imu_config: Mapping[str, int] | None = None) -> None:
        super().__init__(client)
        self.imu_config = ImuConfig(**(imu_config or DEFAULT_IMU_CONFIG))
        self.seq_watch = SeqWatch()

    def initialise(self) -> None:
        self.set_imu_config(self.imu_config)
        self.seq_watch.clear()

    def set_imu_config(self, cfg: ImuConfig) -> None:
        self.call("SET_IMU_CONFIG", accel_fs_g=cfg.accel_fs_g, gyro_fs_dps=cfg.gyro_fs_dps,
                  odr_hz=cfg.odr_hz)
        self.imu_config = cfg

    def get_imu_config(self) -> ImuConfig:
        return ImuConfig(**self.call("GET_IMU_CONFIG"))

    def imu_raw(self, unit: int = 0) -> RawImu:
        seq, accel, gyro = self.imu_sample(unit)
        return RawImu(seq, accel, gyro)

    def imu_sample(self, unit: int = 0) -> tuple[int, tuple[int, int, int], tuple[int, int, int]]:
        """``imu_raw`` as a tuple (seq, accel, gyro): the motion loop and the calibration
        read it ~100 times a second, and a compiled dataclass is built by interpreted code."""
        # seq, accel x y z, gyro x y z: the response's values in order (no dict per sample)
        v = self.call_values("GET_IMU", unit=unit)
        seq: int = v[0]
        if self.seq_watch.restarted(unit, seq, self.clock.now(), self.imu_config.odr_hz):
            self.check_reboot()
        return seq, (v[1], v[2], v[3]), (v[4], v[5], v[6])

    def gyro_aux_raw(self, unit: int = 0) -> tuple[int, tuple[int, int, int]]:
        r = self.call("GET_GYRO_AUX", unit=unit)
        g = r["gyro"]
        return r["seq"], (g[0], g[1], g[2])

    def mag_raw(self) -> tuple[int, tuple[int, int, int]]:
        r = self.call("GET_MAG")
        m = r["mag"]
        return r["seq"], (m[0], m[1], m[2])

    def temperature_c(self) -> tuple[float | None, float | None]:
        r = self.call("GET_TEMPERATURE")

        def conv(v: int) -> float | None:
            return None if v == TEMPERATURE_ABSENT else v / 100.0

        return conv(r["board_centi_c"]), conv(r["probe_centi_c"])

    def proximity(self) -> tuple[int, list[int]]:
        r = self.call("GET_PROXIMITY")
        return r["valid"], list(r["counts"])

    def ambient(self) -> tuple[int, list[int]]:
        r = self.call("GET_AMBIENT")
        return r["valid"], list(r["counts"])

    def presence(self) -> int:
        return int(self.call("GET_PRESENCE")["present"])

    def digital(self) -> int:
        return int(self.call("GET_DIGITAL")["bits"])

    def calibrate_gyro(
        self, n: int = GYRO_CALIBRATION_SAMPLES, unit: int = 0, max_link_failures: int = 50
    ) -> GyroCalibration:
        """The thesis's calibration: robot at rest, n samples at the IMU's output rate.

        A module that stops answering for a while (a reboot takes 200 ms) costs
        samples, not the calibration: up to ``max_link_failures`` consecutive
        failed reads are waited out, one sample period each."""
        period = 1.0 / self.imu_config.odr_hz

        def sample() -> tuple[int, int, int]:
            failures = 0
            while True:
                try:
                    return self.imu_sample(unit)[2]
                except LinkError:
                    failures += 1
                    if failures > max_link_failures:
                        raise
                    self.clock.sleep(period)

        return calibrate_gyro(
            sample,
            self.imu_config.gyro_dps_per_digit,
            n,
            wait=lambda: self.clock.sleep(period),
        )


class CalibratedImu:
    """Physical units for the motion loop: gyro in rad/s (bias removed), accel in g."""

    def __init__(self, sensors: SensorModule, calibration: GyroCalibration, unit: int = 0) -> None:
        self.sensors = sensors
        self.calibration = calibration
        self.unit = unit

    def read_imu(self) -> ImuReading:
        seq, a, gyro = self.sensors.imu_sample(self.unit)
        k = self.sensors.imu_config.accel_g_per_digit
        return ImuReading(self.calibration.rate_rad_s(gyro), (a[0] * k, a[1] * k, a[2] * k), seq)
