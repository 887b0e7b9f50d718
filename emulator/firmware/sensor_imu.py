"""The sensor module firmware's IMU reads (hardware.md section 4, docs/sensors.md).

Per tick of the IMU task, one auto-increment read of STATUS_REG + the six output
bytes of each LIS3DH and L3GD20, and of SYSTEM_STATUS + GYRO data of each
MAX21000, queued back to back as one bus transaction; after a NACK, chip by chip
until the next configuration.

Demand-driven (not ``eager``): when nothing can make that transaction go
otherwise, the chips see the same register accesses at the same instant and the
bus the same wire time, but only the status bytes are looked at; a unit's data
registers are decoded when a command answers with them (``settle``).
"""

from __future__ import annotations

import struct

from emulator.bus import I2CMessage
from emulator.chips import l3gd20 as l3g
from emulator.chips import lis3dh as lis
from emulator.chips import max21000 as mx
from emulator.chips.measuring import MeasuringChip
from emulator.firmware.sensor_bus import BusMaster, InternalBus
from protocol import IMU_UNITS, Presence

_LIS3DH = tuple(Presence.of("LIS3DH", k) for k in range(IMU_UNITS))
_L3GD20 = tuple(Presence.of("L3GD20", k) for k in range(IMU_UNITS))
_MAX21000 = tuple(Presence.of("MAX21000", k) for k in range(IMU_UNITS))
# three axes of a burst read in one call (the IMU task decodes six chips every 10 ms)
_XYZ_S16LE = struct.Struct("<3h")
_XYZ_S16BE = struct.Struct(">3h")
_READ_LEN = 7
_ST_DATA, _MAX_DATA = 0x28, 0x23  # the output registers after the status byte read

PlanEntry = tuple[str, int, int, int]  # (kind, unit, address, sub-address byte)


class ImuReads:
    """The IMU task's bus work and the samples it decoded: state of the running firmware."""

    def __init__(self, master: BusMaster, bus: InternalBus, present: int) -> None:
        self.master = master
        self.bus = bus
        plan: list[PlanEntry] = []
        for k in range(IMU_UNITS):
            if present & _LIS3DH[k]:
                plan.append(("accel", k, lis.ADDRESSES[k], 0xA7))   # STATUS_REG + OUT, bit 7 = increment
            if present & _L3GD20[k]:
                plan.append(("gyro", k, l3g.ADDRESSES[k], 0xA7))
            if present & _MAX21000[k]:
                plan.append(("aux", k, mx.ADDRESSES[k], 0x22))   # SYSTEM_STATUS + GYRO, burst
        self.plan = plan  # fixed at boot: one message pair per fitted inertial chip
        msgs: list[I2CMessage] = []
        for _kind, _k, addr, reg in plan:
            msgs.append(I2CMessage(addr, False, bytes((reg,)), 1))
            msgs.append(I2CMessage(addr, True, b"", _READ_LEN))
        self.msgs = msgs
        self.merged = True  # one transaction for all (False after a NACK)
        self.accel = [[0, 0, 0] for _ in range(IMU_UNITS)]
        self.gyro = [[0, 0, 0] for _ in range(IMU_UNITS)]
        self.aux = [[0, 0, 0] for _ in range(IMU_UNITS)]
        # demand-driven: the chip whose data registers hold a unit's latest sample, not
        # yet decoded (None: the list above is current)
        self._accel_src: list[MeasuringChip | None] = [None] * IMU_UNITS
        self._gyro_src: list[MeasuringChip | None] = [None] * IMU_UNITS
        self._aux_src: list[MeasuringChip | None] = [None] * IMU_UNITS
        self._chips: list[MeasuringChip] = []  # the plan's chips, at bus generation:
        self._chips_gen = -1
        self._wire_ns = 0  # the merged transaction's wire time, at the bit time:
        self._wire_bit_ns = 0

    def read(self, eager: bool) -> tuple[list[bool], list[bool], list[bool]]:
        """One tick's reads: which units got a new accelerometer, gyro and MAX21000 sample."""
        got = ([False] * IMU_UNITS, [False] * IMU_UNITS, [False] * IMU_UNITS)
        if eager or not self.merged or not self._read_deferred(*got):
            self._read(*got)
        return got

    def settle(self, unit: int) -> None:
        """Decode unit ``unit``'s deferred samples (the bytes the eager read would have)."""
        c = self._accel_src[unit]
        if c is not None:
            self._accel_src[unit] = None
            self.accel[unit] = list(_XYZ_S16LE.unpack(c.data_bytes(_ST_DATA, 6)))
        c = self._gyro_src[unit]
        if c is not None:
            self._gyro_src[unit] = None
            self.gyro[unit] = list(_XYZ_S16LE.unpack(c.data_bytes(_ST_DATA, 6)))
        c = self._aux_src[unit]
        if c is not None:
            self._aux_src[unit] = None
            self.aux[unit] = list(_XYZ_S16BE.unpack(c.data_bytes(_MAX_DATA, 6)))

    def _read(self, got_accel: list[bool], got_gyro: list[bool], got_aux: list[bool]) -> None:
        """The reads over the internal bus, every byte decoded."""
        # deferred samples first: a read aborted by a NACK below latches samples the
        # firmware then never sees, which must not be taken for the ones it did see
        for k in range(IMU_UNITS):
            self.settle(k)
        plan = self.plan
        master = self.master
        # the MCU's driver queues the reads back to back: one bus transaction
        res: list[bytes | None] | None = None
        if self.merged:
            res = master.transfer(self.msgs, count_error=False)  # type: ignore[assignment]
        if res is None:
            # somebody NACKed: chip by chip from now on (until the next configuration),
            # so one failing chip neither hides the others nor counts twice; the chips
            # read before the NACK already gave up this period's data
            self.merged = False
            res = [master.read(addr, reg, _READ_LEN) for _kind, _k, addr, reg in plan]
        for (kind, k, _addr, _reg), d in zip(plan, res, strict=True):
            if d is None:
                continue
            if kind == "aux":
                if d[0] & 0x01:
                    self.aux[k] = list(_XYZ_S16BE.unpack_from(d, 1))
                    got_aux[k] = True
            elif d[0] & 0x08:
                v = list(_XYZ_S16LE.unpack_from(d, 1))
                if kind == "accel":
                    self.accel[k] = v
                    got_accel[k] = True
                else:
                    self.gyro[k] = v
                    got_gyro[k] = True

    def _read_deferred(self, got_accel: list[bool], got_gyro: list[bool], got_aux: list[bool]) -> bool:
        """The merged transaction of ``_read`` with its data left in the chips.

        Applies when nothing can make the transaction differ: no tap on the bus
        (capture, faults) and every chip of the plan attached and acknowledging;
        False otherwise, nothing done.
        """
        bus = self.bus
        if bus.taps:
            return False
        chips = self._chips
        if self._chips_gen != bus.generation:  # resolved again after an attach/detach
            chips = []
            for _kind, _k, addr, _reg in self.plan:
                dev = bus.device(addr)
                if not isinstance(dev, MeasuringChip):
                    return False
                chips.append(dev)
            self._chips = chips
            self._chips_gen = bus.generation
        for chip in chips:
            if not chip.powered:
                return False
        now = self.master.clock.now_ns()
        for (kind, k, _addr, reg), chip in zip(self.plan, chips, strict=True):
            st = chip.read_status_deferred(reg, _READ_LEN)
            if kind == "aux":
                if st & 0x01:
                    self._aux_src[k] = chip
                    got_aux[k] = True
            elif st & 0x08:
                if kind == "accel":
                    self._accel_src[k] = chip
                    got_accel[k] = True
                else:
                    self._gyro_src[k] = chip
                    got_gyro[k] = True
        if self._wire_bit_ns != bus.bit_time_ns:
            self._wire_ns = bus.wire_time_of(self.msgs)
            self._wire_bit_ns = bus.bit_time_ns
        bus.account_transaction(self._wire_ns)
        self.master.free_ns = max(self.master.free_ns, now) + self._wire_ns
        return True
