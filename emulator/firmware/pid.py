"""Discrete PID in integer arithmetic, after Atmel application note AVR221.

This is the speed controller of one wheel as the motor controller's C firmware
runs it (hardware.md section 3: "one discrete PID per wheel ... after Atmel
AVR221"). Like AVR221 it works on integers only, with:

- the proportional term on the error,
- the integral as a plain sum of errors, clamped so that the integral term
  alone can never exceed full output (AVR221's ``maxSumError``; this is the
  anti-wind-up: after a long saturation the stored sum is bounded, so the
  overshoot it causes is bounded too),
- the derivative on the *measurement* (``lastProcessValue - processValue``),
  so a setpoint step gives no derivative kick,
- one common scaling division at the end, then an output clamp.

Units follow protocol-v1.md section 5: gains are unsigned Q8.8 (raw / 256);
the output is duty per mille; kp acts on the speed error in mm/s, ki on its
time integral (mm/s x s = mm), kd on its rate (mm/s per s). To make ki and kd
independent of the control period, the period is folded into per-step
factors when the gains are set (AVR221 does the same with its
``P_Factor``/``I_Factor``/``D_Factor``): the step itself is a handful of
integer multiplies and adds.

Where AVR221 guards its int16 terms against overflow (``maxError``), the
C firmware here would use int32/int64 intermediates; Python ints cannot
overflow, and the output clamp bounds everything that leaves the controller.
"""

from __future__ import annotations

from typing import Final

# Q8.8: the common scaling of every term (AVR221 uses SCALING_FACTOR = 128 for
# its own gain format; the protocol fixes 256).
GAIN_SCALE: Final = 256
OUTPUT_MAX: Final = 1000  # duty per mille
# Largest integral term, in output units x GAIN_SCALE: the integral alone may
# drive the output to full scale but no further (wind-up bound).
MAX_I_TERM: Final = OUTPUT_MAX * GAIN_SCALE
_US_PER_S: Final = 1_000_000


def _div_trunc(num: int, den: int) -> int:
    """Integer division rounding toward zero, as C's ``/`` does (Python's ``//`` floors)."""
    return num // den if num >= 0 else -(-num // den)


class Pid:
    """One wheel's controller. ``step(setpoint, measured)`` once per control period."""

    __slots__ = ("kp", "ki", "kd", "period_us", "_i_factor", "_d_factor", "_max_sum",
                 "_sum", "_last", "_primed")

    def __init__(self, kp: int, ki: int, kd: int, period_us: int) -> None:
        if period_us <= 0:
            raise ValueError(f"control period must be positive, got {period_us} us")
        self.period_us = period_us
        self.kp = self.ki = self.kd = 0
        self._i_factor = self._d_factor = 0
        self._max_sum = 0
        self._sum = 0
        self._last = 0
        self._primed = False
        self.set_gains(kp, ki, kd)

    def set_gains(self, kp: int, ki: int, kd: int) -> None:
        """New raw Q8.8 gains (0..65535). Keeps the controller state, re-clamping the sum."""
        for name, g in (("kp", kp), ("ki", ki), ("kd", kd)):
            if not 0 <= g <= 0xFFFF:
                raise ValueError(f"{name} must be a u16 Q8.8 value, got {g}")
        self.kp, self.ki, self.kd = kp, ki, kd
        # i term = ki * sum(e * T) = ki * T * sum(e): T (in us) is folded in here
        # and divided out by 1e6 in step().
        self._i_factor = ki * self.period_us
        # d term = kd * (-d meas) / T; exact for any period that divides 1 s in us.
        self._d_factor = _div_trunc(kd * _US_PER_S, self.period_us)
        # AVR221: maxSumError = MAX_I_TERM / (I_Factor + 1); max(., 1) instead of + 1 lets
        # the integral reach exactly full scale.
        self._max_sum = MAX_I_TERM * _US_PER_S // max(self._i_factor, 1)
        if self._sum > self._max_sum:
            self._sum = self._max_sum
        elif self._sum < -self._max_sum:
            self._sum = -self._max_sum

    def reset(self) -> None:
        """Forget the integral and the last measurement (COAST, mode change, fault)."""
        self._sum = 0
        self._last = 0
        self._primed = False

    @property
    def integral(self) -> int:
        """The stored sum of errors (mm/s x periods), for tests and diagnostics."""
        return self._sum

    def step(self, setpoint: int, measured: int) -> int:
        """One control period: setpoint and measurement in mm/s, returns duty per mille."""
        error = setpoint - measured
        p_term = self.kp * error

        s = self._sum + error
        max_sum = self._max_sum
        if s > max_sum:
            s = max_sum
        elif s < -max_sum:
            s = -max_sum
        self._sum = s
        i_term = _div_trunc(self._i_factor * s, _US_PER_S)

        # Derivative on the measurement; the first step after a reset has no
        # history, so it contributes nothing instead of a spike.
        if self._primed:
            d_term = self._d_factor * (self._last - measured)
        else:
            d_term = 0
            self._primed = True
        self._last = measured

        out = _div_trunc(p_term + i_term + d_term, GAIN_SCALE)
        if out > OUTPUT_MAX:
            return OUTPUT_MAX
        if out < -OUTPUT_MAX:
            return -OUTPUT_MAX
        return out
