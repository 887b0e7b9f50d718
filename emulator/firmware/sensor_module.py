"""Firmware model of the sensor module (I2C slave 0x11): protocol-v1.md sections 4, 6, 7.

It stands in for the C firmware on the module's Kinetis L MCU, whose second
I2C peripheral is master of the internal bus (hardware.md section 4). Like
that firmware it knows the chips only through register transactions on that
bus (the board, emulator/firmware/sensor_board.py, is what they sit on):

- boot: opens every MAX4562, probes each chip by its identity register
  (WHO_AM_I, ID_A..C, MANUFACTURER/DEVICE_ID, PRODUCT_ID behind each branch;
  a MAX4562 by acknowledging a SWITCHSET), builds the presence bit map and
  configures what it found (2 g, 250 dps, 100 Hz by default);
- IMU task at the configured rate: per unit one auto-increment read of
  STATUS_REG + the six output bytes of the LIS3DH and of the L3GD20, and of
  SYSTEM_STATUS + GYRO data of each MAX21000 (emulator/firmware/sensor_imu.py);
  ``seq`` counts new samples;
- magnetometer task at its output rate: STATUS, then the six data bytes;
- temperature task: the TMP421's four temperature bytes;
- the proximity sweep (emulator/firmware/proximity_sweep.py).

Wire time is accounted by the bus driver (emulator/firmware/sensor_bus.py):
each task's transfers start when the bus is free. See docs/sensors.md.
"""

from __future__ import annotations

from typing import Any, ClassVar, Final

import numpy as np
from mypy_extensions import mypyc_attr

from emulator.chips import hmc5883l as hmc
from emulator.chips import l3gd20 as l3g
from emulator.chips import lis3dh as lis
from emulator.chips import max4562 as mux
from emulator.chips import max21000 as mx
from emulator.chips import tmp421 as tmp
from emulator.chips import vcnl4020 as vcnl
from emulator.chips.tmp421 import decode_temperature
from emulator.clock import VirtualClock, round_half_even
from emulator.firmware.base import FirmwareModel
from emulator.firmware.proximity_sweep import (
    N_SWITCHES,
    VCNL_COMMAND,
    BranchSwitches,
    ProximitySweep,
    led_code,
    prox_tag,
)
from emulator.firmware.sensor_board import SensorBoard
from emulator.firmware.sensor_bus import BusMaster
from emulator.firmware.sensor_imu import ACCEL, AUX, GYRO, ImuReads
from emulator.interfaces import Truth
from emulator.sensors.params import SensorModuleParams
from protocol import (
    ALL_PRESENT,
    IMU_UNITS,
    N_PROXIMITY,
    TEMPERATURE_ABSENT,
    ErrorCode,
    Module,
    Presence,
    SensorFault,
    SensorState,
)

STALE_PERIODS: Final = 5  # IMU_STALE after this many sample periods without a new sample


def _s16be(hi: int, lo: int) -> int:
    v = (hi << 8) | lo
    return v - 0x10000 if v & 0x8000 else v




@mypyc_attr(allow_interpreted_subclasses=True)  # users vary the shipped firmware
class SensorModuleFirmware(FirmwareModel):
    MODULE: ClassVar[Module] = Module.SENSOR
    FW_VERSION: ClassVar[tuple[int, int]] = (1, 0)

    def __init__(
        self,
        clock: VirtualClock,
        truth: Truth,
        params: SensorModuleParams | None = None,
        rng: np.random.Generator | None = None,
        unit_rng: np.random.Generator | None = None,
        eager: bool = False,
        **base_kwargs: Any,
    ) -> None:
        if not isinstance(truth, Truth):
            raise TypeError("the sensor module's truth derives from emulator.interfaces.Truth")
        self.truth = truth
        self.params = params if params is not None else SensorModuleParams()
        # eager: every chip sample computed when the firmware reads it off the internal bus;
        # demand-driven (default): computed when a command's answer needs it. The same bytes
        # either way (docs/sensors.md): a switch for tests and benchmarks, not a scenario key
        self._eager = eager
        self._reset_firmware_state()
        base_kwargs.setdefault("protocol_version", self.params.protocol)
        super().__init__(clock, rng=rng, **base_kwargs)
        self.board = SensorBoard(clock, truth, self.params, self.rng, unit_rng)
        self.internal_bus = self.board.bus
        self._new_drivers()

    @property
    def eager(self) -> bool:
        """True: chip samples computed when read off the internal bus (switchable at any time)."""
        return self._eager

    @eager.setter
    def eager(self, value: bool) -> None:
        self._eager = value
        self.sweep.eager = value

    def inject_stuck_branch(self, sensor_index: int) -> None:
        """Fault: the switch elements of sensor ``sensor_index``'s branch stay closed."""
        self.board.inject_stuck_branch(sensor_index)

    def power_off(self) -> None:
        was_powered = self.powered
        super().power_off()
        if was_powered:
            self.board.power_lost()

    def on_power_off(self) -> None:
        self.sweep.stop()  # its step event is its own (not one of the cancelled tasks)

    # -- firmware state ------------------------------------------------------------
    def _reset_firmware_state(self) -> None:
        p = self.params
        self.present = 0
        self.accel_fs_g = p.accel_fs_g
        self.gyro_fs_dps = p.gyro_fs_dps
        self.odr_hz = p.odr_hz
        self._state = SensorState.BOOTING
        self.imu_seq = [0] * IMU_UNITS
        self.aux_seq = [0] * IMU_UNITS
        self.mag_seq = 0
        self.mag = [0, 0, 0]
        self.board_centi_c = TEMPERATURE_ABSENT
        self.probe_centi_c = TEMPERATURE_ABSENT
        self._last_imu_ns = 0
        self._imu_task: Any = None
        self.boot_wire_time_ns = 0
        self.imu_ticks_dropped = 0
    def _new_drivers(self) -> None:
        """The bus driver, the switches and the sweep, from their boot state."""
        self.bus = BusMaster(self.board.bus, self.clock)
        self.switches = BranchSwitches(self.bus, lambda: self.present)
        self.sweep = ProximitySweep(self.clock, self.switches, self.params, self.after,
                                    self.board.branches, self._eager)
        self.imu = ImuReads(self.bus, self.internal_bus, self.present)  # the plan: at boot

    def _settled(self, kind: int) -> list[list[int]]:
        for k in range(IMU_UNITS):
            self.imu.settle(k)
        return self.imu.samples[kind]

    @property
    def accel(self) -> list[list[int]]:
        """Each unit's latest LIS3DH sample, as GET_IMU answers it."""
        return self._settled(ACCEL)

    @property
    def gyro(self) -> list[list[int]]:
        return self._settled(GYRO)

    @property
    def aux(self) -> list[list[int]]:
        return self._settled(AUX)

    @property
    def bus_errors(self) -> int:
        return self.bus.errors

    def on_boot(self, reset_cause: int) -> None:
        self._reset_firmware_state()
        self._new_drivers()
        self._last_imu_ns = self.clock.now_ns()
        self._probe()
        self.imu = ImuReads(self.bus, self.internal_bus, self.present)
        self._configure_imu()
        self._configure_others()
        self._start_imu_task()
        if self.present & Presence.HMC5883L:
            period = 1.0 / self.params.mag_odr_hz
            self.every(period, self._mag_task, start_s=self.clock.now() + 1.5 * period)
        if self.present & Presence.TEMPERATURE:
            self.every(self.params.temp_period_s, self._temp_task, start_s=self.clock.now() + 0.130)
        self._state = SensorState.RUNNING
        # the probe and configuration traffic belongs to the 200 ms boot window
        # (protocol-v1.md section 7); the measured wire time fits in it (docs/sensors.md)
        self.boot_wire_time_ns = self.bus.free_ns - self.clock.now_ns()
        self.bus.free_ns = self.clock.now_ns()
        self.sweep.schedule()

    def faults(self) -> int:
        f = 0
        if self.present != ALL_PRESENT:
            f |= SensorFault.SENSOR_MISSING
        if self.bus.errors:
            f |= SensorFault.INTERNAL_BUS_ERROR
        if self.clock.now_ns() - self._last_imu_ns > STALE_PERIODS * self._imu_period_ns():
            f |= SensorFault.IMU_STALE
        return int(f)

    def state(self) -> int:
        return int(self._state)

    # -- boot ------------------------------------------------------------------------
    def _probe(self) -> None:
        present = 0
        bus = self.bus

        def ident(addr: int, reg: int, expect: bytes) -> bool:
            return bus.read(addr, reg, len(expect), count_error=False) == expect

        for k in range(IMU_UNITS):
            if ident(lis.ADDRESSES[k], 0x0F, bytes((lis.WHO_AM_I_VALUE,))):
                present |= Presence.of("LIS3DH", k)
            if ident(l3g.ADDRESSES[k], 0x0F, bytes((l3g.WHO_AM_I_VALUE,))):
                present |= Presence.of("L3GD20", k)
            if ident(mx.ADDRESSES[k], 0x20, bytes((mx.WHO_AM_I_VALUE,))):
                present |= Presence.of("MAX21000", k)
        if ident(hmc.ADDRESS, 0x0A, hmc.IDENTITY):
            present |= Presence.HMC5883L
        if (ident(tmp.ADDRESS, 0xFE, bytes((tmp.MANUFACTURER_ID,)))
                and ident(tmp.ADDRESS, 0xFF, bytes((tmp.DEVICE_ID,)))):
            present |= Presence.TEMPERATURE
        for j in range(N_SWITCHES):
            # write-only: present when it acknowledges "all switches open"
            if bus.write(mux.BASE_ADDRESS + j, bytes((mux.SWITCHSET,)), count_error=False):
                present |= Presence.of("MAX4562", j)
        self.switches.closed = None
        for i in range(N_PROXIMITY):
            if not present & Presence.of("MAX4562", i // mux.BRANCHES):
                continue
            self.switches.select(i)
            if ident(vcnl.ADDRESS, 0x81, bytes((vcnl.PRODUCT_ID,))):
                present |= Presence.of("VCNL4020", i)
        self.present = int(present)
        self.switches.deselect()

    def _configure_imu(self) -> None:
        fs_a = lis.FS_CODE[self.accel_fs_g]
        odr_a = lis.ODR_CODE[self.odr_hz]
        fs_g = l3g.FS_CODE[self.gyro_fs_dps]
        dr_g = l3g.dr_code_for(self.odr_hz)
        fs_m = mx.FS_CODE[self.gyro_fs_dps]
        odr_m = mx.odr_code_for(self.odr_hz)
        write = self.bus.write
        for k in range(IMU_UNITS):
            if self.present & Presence.of("LIS3DH", k):
                # CTRL_REG1..4 in one auto-increment write: ODR, XYZ on; HR + BDU, full scale
                write(lis.ADDRESSES[k], bytes((0xA0, (odr_a << 4) | 0x07, 0x00, 0x00,
                                                0x80 | (fs_a << 4) | 0x08)))
            if self.present & Presence.of("L3GD20", k):
                write(l3g.ADDRESSES[k], bytes((0xA0, (dr_g << 6) | 0x0F, 0x00, 0x00,
                                                0x80 | (fs_g << 4))))
            if self.present & Presence.of("MAX21000", k):
                write(mx.ADDRESSES[k], bytes((0x21, 0x00)))  # user bank 0
                write(mx.ADDRESSES[k], bytes((0x00, (fs_m << 6) | (mx.PW_NORMAL << 3) | 0x07,
                                               0x00, odr_m)))

    def _configure_others(self) -> None:
        p = self.params
        write = self.bus.write
        if self.present & Presence.HMC5883L:
            # CRA, CRB, MODE from register 0: rate, default gain, continuous
            rate = hmc.RATE_CODE.get(p.mag_odr_hz, 4)
            write(hmc.ADDRESS, bytes((0x00, rate << 2, 0x20, 0x00)))
        if self.present & Presence.TEMPERATURE:
            write(tmp.ADDRESS, bytes((0x09, 0x00)))  # running, standard range
        led = led_code(p)
        for i in range(N_PROXIMITY):
            if not self.present & Presence.of("VCNL4020", i):
                continue
            self.switches.select(i)
            write(vcnl.ADDRESS, bytes((0x82, p.vcnl_prox_rate & 7, led)))
            write(vcnl.ADDRESS, bytes((0x89, 0x00, prox_tag(i))))
            write(vcnl.ADDRESS, bytes((0x80, VCNL_COMMAND)))
        self.switches.deselect()

    # -- IMU ---------------------------------------------------------------------------
    def _imu_period_ns(self) -> int:
        return round_half_even(1e9 / self.odr_hz)

    def _start_imu_task(self) -> None:
        period = 1.0 / self.odr_hz
        # half a period after the chips were (re)started: every read finds one new sample
        self._imu_task = self.every(period, self._imu_task_run, start_s=self.clock.now() + 0.5 * period)

    def _imu_task_run(self) -> None:
        if not self.imu.plan:
            return
        now = self.clock.now_ns()
        if self.bus.free_ns - now > self._imu_period_ns():
            # the last period's reads are still on the wire: the bus cannot keep up
            # with this rate (e.g. 400 Hz at 100 kHz); this tick's reads are dropped
            self.imu_ticks_dropped += 1
            return
        got = self.imu.read(self._eager)
        got_accel = got[ACCEL]
        got_gyro = got[GYRO]
        got_aux = got[AUX]
        has_accel = self.imu.has_accel
        new = False
        for k in range(IMU_UNITS):
            if got_aux[k]:
                self.aux_seq[k] = (self.aux_seq[k] + 1) & 0xFFFF
            # a unit's sample is paced by its accelerometer (100 Hz), the gyro's 95 Hz
            # data rides along; without an accelerometer the gyro paces it
            if got_accel[k] or (got_gyro[k] and not has_accel[k]):
                self.imu_seq[k] = (self.imu_seq[k] + 1) & 0xFFFF
                new = True
        if new:
            self._last_imu_ns = self.clock.now_ns()

    # -- magnetometer, temperature -------------------------------------------------------
    def _mag_task(self) -> None:
        st = self.bus.read(hmc.ADDRESS, 0x09, 1)
        if st is None or not st[0] & 0x01:
            return
        d = self.bus.read(hmc.ADDRESS, 0x03, 6)
        if d is None:
            return
        x, z, y = _s16be(d[0], d[1]), _s16be(d[2], d[3]), _s16be(d[4], d[5])
        self.mag = [x, y, z]
        self.mag_seq = (self.mag_seq + 1) & 0xFFFF

    def _temp_task(self) -> None:
        regs = []
        for r in (0x00, 0x10, 0x01, 0x11):
            d = self.bus.read(tmp.ADDRESS, r, 1)
            if d is None:
                return
            regs.append(d[0])
        self.board_centi_c = round(decode_temperature(regs[0], regs[1]) * 100)
        if regs[3] & 0x01:  # OPEN: no probe on the remote channel
            self.probe_centi_c = TEMPERATURE_ABSENT
        else:
            self.probe_centi_c = round(decode_temperature(regs[2], regs[3]) * 100)

    # -- commands (section 6) -------------------------------------------------------------------
    def cmd_get_imu(self, unit: int) -> dict[str, Any]:
        imu = self.imu
        imu.settle_kind(ACCEL, unit)
        imu.settle_kind(GYRO, unit)
        return {"seq": self.imu_seq[unit], "accel": list(imu.accel[unit]), "gyro": list(imu.gyro[unit])}

    def cmd_get_gyro_aux(self, unit: int) -> dict[str, Any]:
        imu = self.imu
        imu.settle_kind(AUX, unit)
        return {"seq": self.aux_seq[unit], "gyro": list(imu.aux[unit])}

    def cmd_get_mag(self) -> dict[str, Any]:
        return {"seq": self.mag_seq, "mag": list(self.mag)}

    def cmd_get_temperature(self) -> dict[str, Any]:
        return {"board_centi_c": self.board_centi_c, "probe_centi_c": self.probe_centi_c}

    def cmd_set_imu_config(self, accel_fs_g: int, gyro_fs_dps: int, odr_hz: int) -> ErrorCode | None:
        if self._state == SensorState.RECONFIGURING:
            return ErrorCode.NOT_ALLOWED
        self.accel_fs_g, self.gyro_fs_dps, self.odr_hz = accel_fs_g, gyro_fs_dps, odr_hz
        self._state = SensorState.RECONFIGURING
        if self._imu_task is not None:
            self._imu_task.cancel()
            self._imu_task = None
        self._configure_imu()
        self.imu.merged = True
        self.after(self.ready_time_s("SET_IMU_CONFIG"), self._reconfigured)
        return None

    def _reconfigured(self) -> None:
        self._state = SensorState.RUNNING
        self._last_imu_ns = self.clock.now_ns()
        self._start_imu_task()

    def cmd_get_imu_config(self) -> dict[str, Any]:
        return {"accel_fs_g": self.accel_fs_g, "gyro_fs_dps": self.gyro_fs_dps, "odr_hz": self.odr_hz}

    def cmd_get_proximity(self) -> dict[str, Any]:
        return {"valid": self.sweep.valid, "counts": self.sweep.published_prox()}

    def cmd_get_ambient(self) -> dict[str, Any]:
        return {"valid": self.sweep.valid, "counts": list(self.sweep.als_counts)}

    def cmd_get_presence(self) -> dict[str, Any]:
        return {"present": self.present}

    def cmd_get_digital(self) -> dict[str, Any]:
        bits = 0
        for i, s in enumerate(self.board.sharp):
            if self.board.sharp_fitted[i] and s.detected():
                bits |= 1 << i
        return {"bits": bits}
