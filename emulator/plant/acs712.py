"""Allegro ACS712ELCTR-05B Hall current sensor (datasheet figures, hardware.md section 3).

Output = VCC/2 + sensitivity * I; 185 mV/A; zero current 2.5 V at VCC 5 V; about
21 mV peak-to-peak noise at 2 kHz bandwidth; total output error +-1.5 % at 25 degC.
Model (A): each part draws a gain error uniformly within +-1.5 % and a small zero
offset (normal, OFFSET_SIGMA_V); noise is white gaussian with sigma = p-p / 6 per read.
"""

from __future__ import annotations

import numpy as np

from emulator.noise import NormalPool

SENSITIVITY_V_PER_A = 0.185   # (D)
ZERO_CURRENT_V = 2.5          # (D) VCC / 2 at VCC = 5 V
SUPPLY_V = 5.0                # (D) ratiometric at 5 V
TOTAL_ERROR = 0.015           # (D) +-1.5 % total output error
NOISE_PP_V = 0.021            # (D) at 2 kHz filter bandwidth
OFFSET_SIGMA_V = 0.002        # (A) residual zero-current offset per part


class ACS712:
    __slots__ = ("sens_v_per_a", "zero_v", "noise_sigma_v", "_rng", "_pool")

    def __init__(
        self,
        rng: np.random.Generator,
        *,
        sensitivity_v_per_a: float = SENSITIVITY_V_PER_A,
        gain_error_max: float = TOTAL_ERROR,
        offset_sigma_v: float = OFFSET_SIGMA_V,
        noise_pp_v: float = NOISE_PP_V,
    ) -> None:
        self._rng = rng
        gain = 1.0 + float(rng.uniform(-gain_error_max, gain_error_max))
        self.sens_v_per_a = sensitivity_v_per_a * gain
        self.zero_v = ZERO_CURRENT_V + float(rng.normal(0.0, offset_sigma_v)) if offset_sigma_v else ZERO_CURRENT_V
        self.noise_sigma_v = noise_pp_v / 6.0
        # NormalPool over rng, made at the first reading
        self._pool: NormalPool | None = None


    def output_v(self, current_a: float) -> float:
        v = self.zero_v + self.sens_v_per_a * current_a
        if self.noise_sigma_v:
            # the motor controller reads four sensors every 1 ms: block draws instead of
            # one numpy call per read, the same variates in the same order. The pool is
            # made at the first reading, so draws others make from rng while the wheel
            # is built (its encoder phase) come first, as before.
            pool = self._pool
            if pool is None:
                pool = self._pool = NormalPool(self._rng)
            v += self.noise_sigma_v * pool.take()
        if v < 0.0:
            return 0.0
        return SUPPLY_V if v > SUPPLY_V else v

