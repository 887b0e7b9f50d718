"""Vishay VCNL4020 proximity and ambient light sensor (hardware.md section 4, datasheet rev 1.1).

Fixed address 0x13; registers 0x80-0x90. Reads and writes auto-increment the
register pointer (drivers read the 16-bit results in one two-byte read).
Results are unsigned, MSB first. COMMAND b7 always reads 1; b6/b5 (ALS,
proximity data ready) are set by a finished measurement and cleared when the
matching result register is read.

Proximity counts follow the published fit of hardware.md,
counts = a cos(k theta) / d^2 + c (at the fit's LED current, scaled linearly
with the programmed current), plus a per-sensor offset and Gaussian noise of
the fit's variance, clamped to 0..65535. Ambient light is the scenario's lux
at 0.25 lux per count.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from emulator.chips.regmap import OdrTimer, Reg, RegisterChip, RegMap
from emulator.clock import VirtualClock
from emulator.interfaces import Truth
from emulator.sensors.noise import NormalPool
from emulator.sensors.params import ProximityParams

ADDRESS = 0x13
PRODUCT_ID = 0x21

REGMAP = RegMap([
    Reg("COMMAND", 0x80, 0x80, "rw", "b7 lock(1), b6 ALS ready, b5 prox ready, b4 ALS od, b3 prox od, b2 ALS en, b1 prox en, b0 selftimed en"),
    Reg("PRODUCT_ID", 0x81, PRODUCT_ID, "ro", "product 2, revision 1"),
    Reg("PROX_RATE", 0x82, 0x00, "rw", "bits 2:0: 1.95 .. 250 measurements/s"),
    Reg("IR_LED_CURRENT", 0x83, 0x02, "rw", "bits 5:0 x 10 mA, max 20 (200 mA)"),
    Reg("AMBIENT_PARAM", 0x84, 0x1D, "rw", "b7 cont conv, rate[6:4], auto offset b3, averaging[2:0]"),
    Reg("ALS_RESULT_H", 0x85, 0x00, "ro"), Reg("ALS_RESULT_L", 0x86, 0x00, "ro"),
    Reg("PROX_RESULT_H", 0x87, 0x00, "ro"), Reg("PROX_RESULT_L", 0x88, 0x00, "ro"),
    Reg("INT_CTRL", 0x89, 0x00, "rw"),
    Reg("LOW_THRESHOLD_H", 0x8A, 0x00, "rw"), Reg("LOW_THRESHOLD_L", 0x8B, 0x00, "rw"),
    Reg("HIGH_THRESHOLD_H", 0x8C, 0x00, "rw"), Reg("HIGH_THRESHOLD_L", 0x8D, 0x00, "rw"),
    Reg("INT_STATUS", 0x8E, 0x00, "rw", "write 1 to clear"),
    Reg("PROX_ADJUST", 0x8F, 0x01, "rw", "modulator timing"),
])

PROX_RATE_HZ = (1.953125, 3.90625, 7.8125, 16.625, 31.25, 62.5, 125.0, 250.0)
ALS_RATE_HZ = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)
LUX_PER_COUNT = 0.25
ALS_OD_CONVERSION_S = 0.1  # (A) one on-demand ALS conversion with default averaging


class VCNL4020(RegisterChip):
    REGMAP = REGMAP
    LINEAR_START = 0x80
    LINEAR_END = 0x91

    def __init__(self, clock: VirtualClock, truth: Truth, index: int, params: ProximityParams, rng: np.random.Generator) -> None:
        super().__init__()
        self.clock = clock
        self.truth = truth
        self.index = index
        self.params = params
        self._pool = NormalPool(rng)
        self.offset = params.offset_mean + params.offset_sigma * float(rng.standard_normal())
        self._noise_sigma = math.sqrt(params.noise_var)
        self.prox_timer = OdrTimer(clock)
        self.als_timer = OdrTimer(clock)
        self._prox_latched = 0
        self._als_latched = 0
        self._prox_od_at: int | None = None
        self._als_od_at: int | None = None
        self._int_status = 0
        self._cmd = 0      # COMMAND bits 4:0 as written
        self._ready = 0    # COMMAND b6 ALS ready, b5 proximity ready
        self.measurements = 0

    def reset(self) -> None:
        super().reset()
        self.prox_timer.stop()
        self.als_timer.stop()
        self._prox_od_at = None
        self._als_od_at = None
        self._int_status = 0
        self._cmd = 0
        self._ready = 0

    def next_pointer(self, ptr: int, inc: bool) -> int:
        return ptr + 1 if ptr < 0x90 else 0x80

    def on_write(self, addr: int, value: int) -> None:
        regs = self.regs
        if addr == 0x80:
            # b7 reads 1, b6/b5 are the chip's status: only bits 4:0 are the host's
            self._cmd = value & 0x1F
            self._sync_command()
            self._command_changed(value)
        elif addr == 0x82 and self.prox_timer.running:
            self._start_prox()
        elif addr == 0x84 and self.als_timer.running:
            self._start_als()
        elif addr == 0x8E:
            self._int_status &= ~value
            regs[0x8E] = self._int_status

    def _sync_command(self) -> None:
        self.regs[0x80] = 0x80 | self._ready | self._cmd

    def _command_changed(self, value: int) -> None:
        selftimed = value & 0x01
        if selftimed and value & 0x02:
            if not self.prox_timer.running:
                self._start_prox()
        else:
            self.prox_timer.stop()
        if selftimed and value & 0x04:
            if not self.als_timer.running:
                self._start_als()
        else:
            self.als_timer.stop()
        now = self.clock.now_ns()
        if not selftimed:  # on-demand requests are ignored in self-timed mode
            if value & 0x08:
                self._prox_od_at = now + round(self.params.od_conversion_s * 1e9)
            if value & 0x10:
                self._als_od_at = now + round(ALS_OD_CONVERSION_S * 1e9)

    def _start_prox(self) -> None:
        self.prox_timer.start(PROX_RATE_HZ[self.regs[0x82] & 7])
        self._prox_latched = 0

    def _start_als(self) -> None:
        self.als_timer.start(ALS_RATE_HZ[(self.regs[0x84] >> 4) & 7])
        self._als_latched = 0

    def before_read(self, first: int, count: int) -> None:
        if first > 0x88:
            return
        now = self.clock.now_ns()
        if self._prox_od_at is not None and now >= self._prox_od_at:
            self._prox_od_at = None
            self._cmd &= ~0x08
            self._measure_prox()
        elif self.prox_timer.running:
            idx = self.prox_timer.index()
            if idx > self._prox_latched:
                self._prox_latched = idx
                self._measure_prox()
        if self._als_od_at is not None and now >= self._als_od_at:
            self._als_od_at = None
            self._cmd &= ~0x10
            self._measure_als()
        elif self.als_timer.running:
            idx = self.als_timer.index()
            if idx > self._als_latched:
                self._als_latched = idx
                self._measure_als()
        self._sync_command()

    def proximity_counts(self, distance_m: float, angle_rad: float) -> float:
        """The noiseless count of a surface at ``distance_m``, ``angle_rad`` off axis."""
        p = self.params
        led = min(self.regs[0x83] & 0x3F, 20) * 10
        signal = 0.0
        if math.isfinite(distance_m):
            d = max(distance_m, 0.001)
            signal = max(p.fit_a * max(math.cos(p.fit_angle_k * angle_rad), 0.0) / (d * d) + p.fit_c, 0.0)
        return signal * led / p.led_ref_ma + self.offset

    def _measure_prox(self) -> None:
        self.measurements += 1
        d, theta = self.truth.proximity_target(self.index)
        c = self.proximity_counts(d, theta) + self._noise_sigma * self._pool.take()
        n = max(0, min(65535, round(c)))
        self.regs[0x87], self.regs[0x88] = n >> 8, n & 0xFF
        self._ready |= 0x20

    def _measure_als(self) -> None:
        p = self.params
        c = p.ambient_lux / LUX_PER_COUNT * (1.0 + p.als_noise_frac * self._pool.take())
        n = max(0, min(65535, round(c)))
        self.regs[0x85], self.regs[0x86] = n >> 8, n & 0xFF
        self._ready |= 0x40

    def after_read(self, addrs: Sequence[int]) -> None:
        # membership tests, not a loop over the bytes: every sweep read covers 11 of them
        if 0x87 in addrs or 0x88 in addrs:
            self._ready &= ~0x20
        if 0x85 in addrs or 0x86 in addrs:
            self._ready &= ~0x40
        self._sync_command()
