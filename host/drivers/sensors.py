"""Sensor module (0x11) driver, and ``CalibratedImu``, the executor's ``Imu``. Its rules
(the IMU configuration, GET_IMU's sample counter) are ``host.drivers.rules.SensorModuleRules``."""

from __future__ import annotations

from collections.abc import Mapping
from enum import IntFlag
from typing import ClassVar

from host.drivers.base import ModuleDriver
from host.drivers.imu_seq import SeqWatch
from host.drivers.rules import SensorModuleRules
from host.drivers.values import ImuConfig as ImuConfig
from host.drivers.values import RawImu as RawImu
from host.link import LinkError, ProtocolClient
from host.localization.calibration import GyroCalibration, calibrate_gyro
from host.motion.interfaces import ImuReading
from host.robot_constants import GYRO_CALIBRATION_SAMPLES
from protocol import TEMPERATURE_ABSENT, ModuleId, SensorFault


class SensorModule(ModuleDriver):
    EXPECTED_MODULE_ID: ClassVar[int] = ModuleId.SENSOR
    FAULTS: ClassVar[type[IntFlag] | None] = SensorFault

    def __init__(self, client: ProtocolClient, imu_config: Mapping[str, int] | None = None) -> None:
        self.sensor_rules = SensorModuleRules(client.address, client.note_rejected, imu_config)
        super().__init__(client, self.sensor_rules)

    @property
    def imu_config(self) -> ImuConfig:
        return self.sensor_rules.imu_config

    @property
    def seq_watch(self) -> SeqWatch:
        return self.sensor_rules.seq_watch

    def set_imu_config(self, cfg: ImuConfig) -> None:
        self._run(self.sensor_rules.set_imu_config(cfg))

    def get_imu_config(self) -> ImuConfig:
        return ImuConfig(**self.ask("GET_IMU_CONFIG")._asdict())

    def imu_raw(self, unit: int = 0) -> RawImu:
        seq, accel, gyro = self.imu_sample(unit)
        return RawImu(seq, accel, gyro)

    def imu_sample(self, unit: int = 0) -> tuple[int, tuple[int, int, int], tuple[int, int, int]]:
        """``imu_raw`` as a tuple (seq, accel, gyro): the motion loop and the calibration
        read it ~100 times a second, and a compiled dataclass is built by interpreted code."""
        rules = self.sensor_rules
        if not rules.quiet():
            return self._run(rules.imu_sample(unit))
        r = self._ask_quiet("GET_IMU", {"unit": unit})  # the plan's usual path (ModuleDriver.ask)
        if rules.imu_restarted(unit, r.seq, self.clock.now()):
            self.check_reboot()
        return r.seq, r.accel, r.gyro

    def gyro_aux_raw(self, unit: int = 0) -> tuple[int, tuple[int, int, int]]:
        r = self.ask("GET_GYRO_AUX", unit=unit)
        return r.seq, r.gyro

    def mag_raw(self) -> tuple[int, tuple[int, int, int]]:
        r = self.ask("GET_MAG")
        return r.seq, r.mag

    def temperature_c(self) -> tuple[float | None, float | None]:
        r = self.ask("GET_TEMPERATURE")

        def conv(v: int) -> float | None:
            return None if v == TEMPERATURE_ABSENT else v / 100.0

        return conv(r.board_centi_c), conv(r.probe_centi_c)

    def proximity(self) -> tuple[int, list[int]]:
        r = self.ask("GET_PROXIMITY")
        return r.valid, list(r.counts)

    def ambient(self) -> tuple[int, list[int]]:
        r = self.ask("GET_AMBIENT")
        return r.valid, list(r.counts)

    def presence(self) -> int:
        return int(self.ask("GET_PRESENCE").present)

    def digital(self) -> int:
        return int(self.ask("GET_DIGITAL").bits)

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
