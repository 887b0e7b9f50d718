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
from typing import Final

from emulator.bus import I2CMessage
from emulator.chips import l3gd20 as l3g
from emulator.chips import lis3dh as lis
from emulator.chips import max21000 as mx
from emulator.chips.measuring import MeasuringChip
from emulator.firmware.sensor_bus import BusMaster, InternalBus
from protocol import IMU_UNITS, Presence

# three axes of a burst read in one call (the IMU task decodes six chips every 10 ms)
_XYZ_S16LE = struct.Struct("<3h")
_XYZ_S16BE = struct.Struct(">3h")
_READ_LEN: Final = 7
ACCEL: Final = 0  # the kinds of sample: LIS3DH, L3GD20, MAX21000
GYRO: Final = 1
AUX: Final = 2
_NEW_DATA: Final[tuple[int, ...]] = (0x08, 0x08, 0x01)  # per kind: the status bit of a new sample (ZYXDA, new data)
_FORMAT: Final[tuple[struct.Struct, ...]] = (_XYZ_S16LE, _XYZ_S16LE, _XYZ_S16BE)
_DATA_ADDR: Final[tuple[int, ...]] = (0x28, 0x28, 0x23)  # the output registers after the status byte

PlanEntry = tuple[int, int, int, int]  # (kind, unit, address, sub-address byte)


class ImuReads:
    """The IMU task's bus work and the samples it decoded: state of the running firmware."""

    def __init__(self, master: BusMaster, bus: InternalBus, present: int) -> None:
        self.master = master
        self.bus = bus
        plan: list[PlanEntry] = []
        for k in range(IMU_UNITS):
            if present & Presence.of("LIS3DH", k):
                plan.append((ACCEL, k, lis.ADDRESSES[k], 0xA7))   # STATUS_REG + OUT, bit 7 = increment
            if present & Presence.of("L3GD20", k):
                plan.append((GYRO, k, l3g.ADDRESSES[k], 0xA7))
            if present & Presence.of("MAX21000", k):
                plan.append((AUX, k, mx.ADDRESSES[k], 0x22))   # SYSTEM_STATUS + GYRO, burst
        self.plan = plan  # fixed at boot: one message pair per fitted inertial chip
        # per unit: an accelerometer paces its samples (else its gyro does)
        self.has_accel = [bool(present & Presence.of("LIS3DH", k)) for k in range(IMU_UNITS)]
        # the plan's columns, for the per-tick loops (no tuple unpacking there)
        self._kinds = [e[0] for e in plan]
        self._units = [e[1] for e in plan]
        self._regs = [e[3] for e in plan]
        self._new_bits = [_NEW_DATA[e[0]] for e in plan]
        msgs: list[I2CMessage] = []
        for _kind, _k, addr, reg in plan:
            msgs.append(I2CMessage(addr, False, bytes((reg,)), 1))
            msgs.append(I2CMessage(addr, True, b"", _READ_LEN))
        self.msgs = msgs
        self.merged = True  # one transaction for all (False after a NACK)
        # per kind and unit, the latest sample; demand-driven, the chip whose data
        # registers hold a newer one not yet decoded (None: the sample here is current)
        self.samples = [[[0, 0, 0] for _ in range(IMU_UNITS)] for _kind in range(3)]
        self._src: list[list[MeasuringChip | None]] = [[None] * IMU_UNITS for _kind in range(3)]
        self.accel, self.gyro, self.aux = self.samples
        self._chips: list[MeasuringChip] = []  # the plan's chips, at bus generation:
        self._chips_gen = -1
        self._wire_ns = 0  # the merged transaction's wire time, at the bit time:
        self._wire_bit_ns = 0
        self._got = [[False] * IMU_UNITS for _kind in range(3)]

    def read(self, eager: bool) -> list[list[bool]]:
        """One tick's reads: per kind (ACCEL, GYRO, AUX), which units got a new sample
        (the lists are reused by the next tick)."""
        got = self._got
        for flags in got:
            for k in range(IMU_UNITS):
                flags[k] = False
        if eager or not self.merged or not self._read_deferred(got):
            self._read(got)
        return got

    def settle(self, unit: int) -> None:
        """Decode unit ``unit``'s deferred samples (the bytes the eager read would have)."""
        for kind in (ACCEL, GYRO, AUX):
            self.settle_kind(kind, unit)

    def settle_kind(self, kind: int, unit: int) -> None:
        """``settle`` for one kind of sample (a command answers with some kinds only; the
        others stay deferred and give the same bytes whenever they are asked for)."""
        src = self._src[kind]
        c = src[unit]
        if c is not None:
            src[unit] = None
            c.materialize()  # ``data_bytes`` decoded in place: no copy of the six bytes
            self.samples[kind][unit] = list(_FORMAT[kind].unpack_from(c.regs, _DATA_ADDR[kind]))

    def _read(self, got: list[list[bool]]) -> None:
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
            if d is not None and d[0] & _NEW_DATA[kind]:
                self.samples[kind][k] = list(_FORMAT[kind].unpack_from(d, 1))
                got[kind][k] = True

    def _read_deferred(self, got: list[list[bool]]) -> bool:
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
        kinds = self._kinds
        units = self._units
        regs = self._regs
        new_bits = self._new_bits
        src = self._src
        for n in range(len(chips)):
            chip = chips[n]
            if chip.read_status_deferred(regs[n], _READ_LEN) & new_bits[n]:
                kind = kinds[n]
                k = units[n]
                src[kind][k] = chip
                got[kind][k] = True
        if self._wire_bit_ns != bus.bit_time_ns:
            self._wire_ns = bus.transaction_time_ns(self.msgs)
            self._wire_bit_ns = bus.bit_time_ns
        bus.account_transaction(self._wire_ns)
        self.master.free_ns = max(self.master.free_ns, now) + self._wire_ns
        return True
