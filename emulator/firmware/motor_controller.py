"""Firmware model of the motor controller (I2C slave 0x10): protocol-v1.md sections 4, 5, 7.

It stands in for the C firmware on the Kinetis L MCU (hardware.md section 3).
Like that firmware it reaches the robot only through its peripherals: the
bridge inputs and PWM (``WheelIO.set_bridge``), the bridges' ALERT lines, the
ADC channels of the ACS712 current sensors, the quadrature counters, and the
motor-line divider (``MotorSupply``). It never sees the plant's true speed or
current: GET_SPEED is the count difference over one control period, GET_CURRENT
is the ACS712 voltage as its ADC digitised it.

One periodic task, the control tick (``MotorControllerParams.control_period_s``,
10 ms by default), does in this order:

1. latch the four encoder counters (GET_ENCODERS reports these and the latch time),
2. speed = count difference over the period, converted with the nominal 114 mm
   wheel, so at low speed the measurement moves in steps of one count per
   period (6.2 mm/s at 10 ms) exactly as on the robot,
3. sample the four current channels and the motor line,
4. latch faults (bridge ALERT, overcurrent) and act on them,
5. in SPEED mode run one AVR221 PID per wheel and write the duty to the bridges.

The watchdog is a one-shot timer armed at the last accepted request + timeout,
so it trips exactly ``timeout_ms`` after the host went silent.

All arithmetic in the tick is on Python ints, the way the C firmware does it
on a Cortex-M0+ without an FPU, and cheap: a few dozen operations per wheel.
Design choices the spec leaves open are documented in docs/motor_controller.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar, Final

import numpy as np
from mypy_extensions import mypyc_attr

from emulator.clock import PRIORITY_FIRMWARE, Event, VirtualClock, round_half_even
from emulator.firmware.base import FirmwareModel
from emulator.firmware.motor_params import MotorControllerParams
from emulator.firmware.pid import Pid
from emulator.interfaces import BridgeMode, MotorSupply, WheelIO
from protocol import ALL_WHEELS, N_WHEELS, DriveMode, ErrorCode, Module, MotorFault

_I32: Final = 1 << 32
_I32_HALF: Final = 1 << 31


def _wrap_i32(x: int) -> int:
    """Two's complement 32-bit wrap, as the MCU's int32 counter and subtraction do."""
    return ((x + _I32_HALF) & (_I32 - 1)) - _I32_HALF


def _sat16(x: int) -> int:
    return 32767 if x > 32767 else (-32768 if x < -32768 else x)



@mypyc_attr(allow_interpreted_subclasses=True)  # users vary the shipped firmware
class MotorControllerFirmware(FirmwareModel):
    """The motor-controller module's firmware; see the module docstring."""

    MODULE: ClassVar[Module] = Module.MOTOR
    FW_VERSION: ClassVar[tuple[int, int]] = (1, 0)

    def __init__(
        self,
        clock: VirtualClock,
        wheels: Sequence[WheelIO],
        supply: MotorSupply,
        params: MotorControllerParams | None = None,
        rng: np.random.Generator | None = None,
        **base_kwargs: Any,
    ) -> None:
        if len(wheels) != N_WHEELS:
            raise ValueError(f"the motor controller drives 4 wheels, got {len(wheels)}")
        if not all(isinstance(w, WheelIO) for w in wheels) or not isinstance(supply, MotorSupply):
            raise TypeError("the motor controller's wheels and supply derive from "
                            "emulator.interfaces.WheelIO and MotorSupply")
        self.wheels = list(wheels)
        self.supply = supply
        self.params = params if params is not None else MotorControllerParams()
        p = self.params
        p.check()
        base_kwargs.setdefault("boot_time_s", p.boot_time_s)
        base_kwargs.setdefault("ready_time_scale", p.ready_time_scale)
        base_kwargs.setdefault("protocol_version", p.protocol)
        self.period_s = p.control_period_s
        self.period_us = round(p.control_period_s * 1e6)
        # speed [mm/s] = counts * (pi D / CPR) / T, as one integer ratio: counts * num / den
        circ_nm = round(math.pi * p.wheel_diameter_mm * 1e6)
        self._speed_num = circ_nm
        self._speed_den = p.counts_per_rev * self.period_us
        # current [mA] = (code - zero) * vref / (2^bits * divider * sensitivity), in Q16
        uv_per_code = p.adc_vref_v * 1e6 / (1 << p.adc_bits)
        uv_per_ma = p.acs712_divider * p.acs712_sensitivity_mv_per_a  # mV/A == uV/mA
        self._ma_q16 = round(uv_per_code / uv_per_ma * 65536)
        # zero of the current channels in ADC codes x 16 (4 fractional bits keep the
        # averaged boot calibration finer than one code)
        self._nominal_zero16 = round(
            16 * p.acs712_zero_v * p.acs712_divider / p.adc_vref_v * (1 << p.adc_bits)
        )
        self._init_state()
        super().__init__(clock, rng=rng, **base_kwargs)

    # -- state ------------------------------------------------------------------
    def _init_state(self) -> None:
        """Every variable from its boot default (the C firmware's .data/.bss)."""
        p = self.params
        self.mode = DriveMode.COAST
        # the latched faults (GET_STATUS; MOTOR_SUPPLY_LOW is not latched: ``faults``)
        self._bridge_alert = False
        self._overcurrent = False
        self._watchdog_tripped = False
        self._supply_mv = 0
        self.watchdog_ms = p.watchdog_ms
        self._gains = [(p.kp, p.ki, p.kd) for _ in range(N_WHEELS)]
        self._pids = [Pid(p.kp, p.ki, p.kd, self.period_us) for _ in range(N_WHEELS)]
        self._setpoints = [0] * N_WHEELS
        self._duty = [0] * N_WHEELS  # applied, signed per mille
        # the inputs last written to each bridge pair (mode None: none yet)
        self._bridge_mode: list[BridgeMode | None] = [None] * N_WHEELS
        self._bridge_duty: list[int] = [0] * N_WHEELS
        self._enc_base = [0] * N_WHEELS
        self._counts = [0] * N_WHEELS
        self._latch_ms = 0
        self._speeds = [0] * N_WHEELS
        self._zero16 = [self._nominal_zero16] * N_WHEELS
        self._current_ma = [0] * N_WHEELS
        self._current_filt = [0] * N_WHEELS
        self._last_rx_ns = 0
        self._wd_event: Event | None = None
        self._tick_event: Event | None = None

    # -- FirmwareModel hooks ----------------------------------------------------------
    def on_boot(self, reset_cause: int) -> None:
        self._init_state()
        self._write_all(BridgeMode.OFF, 0)
        # The counters start from zero at boot: remember where the hardware count is.
        self._enc_base = [w.encoder_count() for w in self.wheels]
        # Auto-zero the ACS712 channels while the bridges are off (no current can
        # flow): removes the sensor's zero offset error (+-1.5 %) from GET_CURRENT.
        p = self.params
        n = max(1, p.current_zero_samples)
        for i, w in enumerate(self.wheels):
            z16 = sum(w.read_current_adc() for _ in range(n)) * 16 // n
            if abs(z16 - self._nominal_zero16) <= 16 * p.current_zero_tolerance_codes:
                self._zero16[i] = z16
        self._supply_mv = self._read_supply_mv()
        self._last_rx_ns = self.clock.now_ns()
        self._tick_event = self.every(self.period_s, self._tick)

    def on_power_off(self) -> None:
        # MCU pins released: the bridge inputs are pulled low, (0,0) = outputs off.
        for w in self.wheels:
            w.set_bridge(BridgeMode.OFF, 0)
        self._cancel_watchdog()
        self._init_state()

    def faults(self) -> int:
        f = 0
        if self._bridge_alert:
            f |= MotorFault.BRIDGE_ALERT
        if self._overcurrent:
            f |= MotorFault.OVERCURRENT
        if self._watchdog_tripped:
            f |= MotorFault.WATCHDOG
        if self._supply_mv < self.params.supply_low_mv:
            f |= MotorFault.MOTOR_SUPPLY_LOW
        return int(f)

    def state(self) -> int:
        return int(self.mode)

    def on_request_accepted(self, name: str) -> None:
        # Any accepted request feeds the watchdog; the armed timer re-checks the deadline.
        self._last_rx_ns = self.clock.now_ns()

    # -- bridges ------------------------------------------------------------------------
    def _write(self, i: int, mode: BridgeMode, duty: int) -> None:
        # Only touch the bridge when its inputs change (a register write on the MCU).
        if self._bridge_mode[i] is not mode or self._bridge_duty[i] != duty:
            self._bridge_mode[i] = mode
            self._bridge_duty[i] = duty
            self.wheels[i].set_bridge(mode, duty)

    def _write_all(self, mode: BridgeMode, duty: int) -> None:
        for i in range(N_WHEELS):
            self._write(i, mode, duty)
            self._duty[i] = 0

    def _drive(self, i: int, duty: int) -> None:
        """Signed duty per mille to wheel i's bridge pair."""
        self._duty[i] = duty
        if duty >= 0:
            self._write(i, BridgeMode.FORWARD, duty)
        else:
            self._write(i, BridgeMode.REVERSE, -duty)

    def _coast(self) -> None:
        self.mode = DriveMode.COAST
        self._write_all(BridgeMode.OFF, 0)
        for pid in self._pids:
            pid.reset()
        self._setpoints = [0] * N_WHEELS

    # -- measurement ----------------------------------------------------------------------
    def _read_supply_mv(self) -> int:
        mv = round_half_even(self.supply.motor_supply_v() * 1000)
        return 0 if mv < 0 else (0xFFFF if mv > 0xFFFF else mv)

    def _alert_bits(self) -> int:
        bits = 0
        for i, w in enumerate(self.wheels):
            if w.alert:
                bits |= 1 << i
        return bits

    # -- the control tick ---------------------------------------------------------------------
    def _tick(self) -> None:
        wheels = self.wheels
        counts = self._counts
        speeds = self._speeds
        num, den = self._speed_num, self._speed_den
        half = den // 2
        ma_q16 = self._ma_q16
        shift = self.params.overcurrent_filter_shift
        filt = self._current_filt
        cur = self._current_ma
        zero16 = self._zero16
        for i in range(N_WHEELS):
            w = wheels[i]
            enc = w.encoder_count()
            adc = w.read_current_adc()
            c = _wrap_i32(enc - self._enc_base[i])
            d = _wrap_i32(c - counts[i])
            counts[i] = c
            # d counts in one period -> mm/s, rounded to nearest
            speeds[i] = (d * num + half) // den if d >= 0 else -((-d * num + half) // den)
            # ACS712 through the ADC; the sensor is wired so that forward drive
            # current reads above zero ("signed with the drive direction")
            x = (adc * 16 - zero16[i]) * ma_q16
            ma = x >> 20 if x >= 0 else -((-x) >> 20)
            cur[i] = ma
            filt[i] += (ma - filt[i]) >> shift
        self._latch_ms = self.uptime_ms()
        self._supply_mv = self._read_supply_mv()

        alert = self._alert_bits()
        if alert:
            # A tripped bridge: latch the fault and stop the whole robot (one dead
            # wheel on a skid-steer base would make it veer).
            self._bridge_alert = True
            if self.mode is DriveMode.SPEED or self.mode is DriveMode.DUTY:
                self._coast()
        limit = self.params.overcurrent_ma
        for f in filt:
            if f > limit or -f > limit:
                self._overcurrent = True
                break

        if self.mode is DriveMode.SPEED:
            if self._supply_mv < self.params.supply_low_mv:
                # The bridges cannot drive below 10 V: hold the loop at rest rather
                # than let the integrators wind up and lurch when the line returns.
                for i in range(N_WHEELS):
                    self._pids[i].reset()
                    self._drive(i, 0)
            else:
                sp = self._setpoints
                pids = self._pids
                for i in range(N_WHEELS):
                    self._drive(i, pids[i].step(sp[i], speeds[i]))

    # -- watchdog ---------------------------------------------------------------------------
    def _cancel_watchdog(self) -> None:
        if self._wd_event is not None:
            self._wd_event.cancel()
            self._wd_event = None

    def _arm_watchdog(self) -> None:
        """Make sure a check is scheduled for the current deadline (if the watchdog matters)."""
        self._cancel_watchdog()
        if self.watchdog_ms and (self.mode is DriveMode.SPEED or self.mode is DriveMode.DUTY):
            due = self._last_rx_ns + self.watchdog_ms * 1_000_000
            self._wd_event = self.clock.schedule_at_ns(
                max(due, self.clock.now_ns()), self._watchdog_check, priority=PRIORITY_FIRMWARE
            )

    def _watchdog_check(self) -> None:
        self._wd_event = None
        if not self.running or not self.watchdog_ms or not (
                self.mode is DriveMode.SPEED or self.mode is DriveMode.DUTY):
            return
        due = self._last_rx_ns + self.watchdog_ms * 1_000_000
        if self.clock.now_ns() >= due:
            self._coast()
            self._watchdog_tripped = True
        else:
            # fed since the timer was armed: wait for the new deadline
            self._wd_event = self.clock.schedule_at_ns(
                due, self._watchdog_check, priority=PRIORITY_FIRMWARE
            )

    # -- commands of section 5 --------------------------------------------------------------------
    def cmd_set_speed(self, speeds_mm_s: list[int]) -> ErrorCode | None:
        if self._bridge_alert:
            return ErrorCode.NOT_ALLOWED
        if self.mode is not DriveMode.SPEED:
            # entering closed loop: fresh integrators, derivative history primed on
            # the first tick, so no bump from a previous mode
            for pid in self._pids:
                pid.reset()
            self.mode = DriveMode.SPEED
        self._setpoints = list(speeds_mm_s)
        self._watchdog_tripped = False
        self._last_rx_ns = self.clock.now_ns()
        self._arm_watchdog()
        return None

    def cmd_set_duty(self, duties_permille: list[int]) -> ErrorCode | None:
        if self._bridge_alert:
            return ErrorCode.NOT_ALLOWED
        self.mode = DriveMode.DUTY
        for pid in self._pids:
            pid.reset()
        self._setpoints = [0] * N_WHEELS
        # open loop: the PWM registers are written right away, not at the next tick
        for i, d in enumerate(duties_permille):
            self._drive(i, d)
        self._watchdog_tripped = False
        self._last_rx_ns = self.clock.now_ns()
        self._arm_watchdog()
        return None

    def cmd_coast(self) -> None:
        self._coast()
        self._cancel_watchdog()

    def cmd_brake(self) -> None:
        self._coast()
        self.mode = DriveMode.BRAKE
        self._write_all(BridgeMode.BRAKE, 0)

    def cmd_set_pid(self, wheel: int, kp: int, ki: int, kd: int) -> None:
        targets = range(N_WHEELS) if wheel == ALL_WHEELS else (wheel,)
        for i in targets:
            self._gains[i] = (kp, ki, kd)
            self._pids[i].set_gains(kp, ki, kd)

    def cmd_get_pid(self, wheel: int) -> dict[str, int]:
        kp, ki, kd = self._gains[wheel]
        return {"kp": kp, "ki": ki, "kd": kd}

    def cmd_set_watchdog(self, timeout_ms: int) -> None:
        self.watchdog_ms = timeout_ms
        self._last_rx_ns = self.clock.now_ns()
        self._arm_watchdog()

    def cmd_clear_faults(self) -> ErrorCode | None:
        # Check every cause before changing anything (a rejected request changes no state).
        if self._overcurrent:
            limit = self.params.overcurrent_ma
            if any(f > limit or -f > limit for f in self._current_filt):
                return ErrorCode.NOT_ALLOWED
        if self._alert_bits():
            # Try to release every tripped bridge; any that stays tripped means the
            # cause (overtemperature, short) persists.
            released = [w.clear_alert() for w in self.wheels if w.alert]
            if not all(released) or self._alert_bits():
                return ErrorCode.NOT_ALLOWED
        self._bridge_alert = self._overcurrent = self._watchdog_tripped = False
        return None

    def cmd_get_encoders(self) -> dict[str, Any]:
        return {"timestamp_ms": self._latch_ms, "counts": list(self._counts)}

    def cmd_get_speed(self) -> dict[str, Any]:
        return {"speeds_mm_s": [_sat16(s) for s in self._speeds]}

    def cmd_get_current(self) -> dict[str, Any]:
        return {"currents_ma": [_sat16(c) for c in self._current_ma]}

    def cmd_get_drive(self) -> dict[str, Any]:
        return {
            "mode": int(self.mode),
            "alert": self._alert_bits(),
            "duties_permille": list(self._duty),
            "motor_supply_mv": self._supply_mv,
        }


__all__ = ["MotorControllerFirmware", "MotorControllerParams"]
