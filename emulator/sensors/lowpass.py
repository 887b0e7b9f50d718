"""A MEMS gyroscope's digital low-pass filter, as the lag it puts on the measured rate.

The L3GD20 filters its rate output with a user-selected cut-off (DR/BW table of the
datasheet; 12.5 Hz at 95 Hz output rate with BW = 00, the sensor module's setting). Modelled
as a first-order filter with time constant 1 / (2 pi f_c) - a group delay of 12.7 ms at
12.5 Hz - on the true rate, before the error model: a turning robot's measured rate lags
its true rate by about that much, and so does a heading integrated from it.

The chip samples the truth only when a sample is latched (demand-driven), so the filter is
advanced over the time since its last input, exactly for an input that changes linearly
between the two samples. The error model's white noise is added after it (its density is
the datasheet's figure for the filtered output).
"""

from __future__ import annotations

import math


class RateLowPass:
    """First-order low-pass on three axes; ``cutoff_hz <= 0`` passes the input through."""

    def __init__(self, cutoff_hz: float = 0.0) -> None:
        self.tau_s = 0.0
        self._e = 1.0  # exp(-dt / tau) of the last (dt, tau)
        self._e_dt = 0.0
        self._e_tau = 0.0
        self.set_cutoff(cutoff_hz)
        self.reset()

    def set_cutoff(self, cutoff_hz: float) -> None:
        self.tau_s = 1.0 / (2.0 * math.pi * cutoff_hz) if cutoff_hz > 0.0 else 0.0

    def reset(self) -> None:
        """Forget the state: the next input is taken as the filter's settled output."""
        self._t_ns: int | None = None
        self._x = (0.0, 0.0, 0.0)
        self._y = (0.0, 0.0, 0.0)

    def filter(self, x: tuple[float, float, float], t_ns: int) -> tuple[float, float, float]:
        """The filtered value at ``t_ns`` of an input that is ``x`` there and ran linearly from
        the previous call's input (y' = (x - y) / tau, solved exactly over the interval)."""
        if self.tau_s <= 0.0 or self._t_ns is None:
            self._t_ns, self._x, self._y = t_ns, x, x
            return x
        dt = (t_ns - self._t_ns) * 1e-9
        self._t_ns = t_ns
        if dt <= 0.0:
            return self._y
        tau = self.tau_s
        if dt != self._e_dt or tau != self._e_tau:  # the samples come at a fixed rate
            self._e = math.exp(-dt / tau)
            self._e_dt = dt
            self._e_tau = tau
        e = self._e
        a0, a1, a2 = self._x
        b0, b1, b2 = self._y
        x0, x1, x2 = x
        # x(t) = a + s t  ->  y(dt) = x(dt) - s tau + (b - a + s tau) e^(-dt / tau), per axis
        y = (x0 - (x0 - a0) / dt * tau + (b0 - a0 + (x0 - a0) / dt * tau) * e,
             x1 - (x1 - a1) / dt * tau + (b1 - a1 + (x1 - a1) / dt * tau) * e,
             x2 - (x2 - a2) / dt * tau + (b2 - a2 + (x2 - a2) / dt * tau) * e)
        self._x = x
        self._y = y
        return y
