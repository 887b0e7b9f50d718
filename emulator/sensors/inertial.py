"""Error model of a three-axis inertial or magnetic sensor.

measured = (1 + k_T dT) * M @ truth + b0 + b_T dT + b_GM(t) + w

- M = diag(1 + scale error) + cross-axis terms (misalignment and cross-axis
  sensitivity folded together), drawn once per chip from the scenario sigmas;
- b0: fixed bias (scenario) plus a turn-on bias drawn per chip;
- b_T dT: bias temperature coefficient per axis, dT from the reference 25 degC;
- k_T dT: sensitivity temperature coefficient;
- b_GM: bias instability, a first-order Gauss-Markov process per axis with
  stationary sigma ``bias_instability`` and correlation time ``bias_tau_s``
  (for observation times well below tau it is a random walk of rate
  sigma * sqrt(2 / tau));
- w: white noise, sigma = noise_density * sqrt(bandwidth), bandwidth set by the
  chip from its output data rate.

Values are in the chip's natural unit (g, dps, gauss); the chip quantises and
saturates. All scalar Python: one sample is a few dozen float operations.
"""

from __future__ import annotations

import math

import numpy as np

from emulator.noise import NormalPool
from emulator.sensors.params import InertialParams

_MAX_PENDING = 1024  # runs of deferred samples kept before they are caught up anyway


class InertialModel:
    """One chip's error state. ``measure`` is called once per output sample."""

    def __init__(self, params: InertialParams, rng: np.random.Generator,
                 unit_rng: np.random.Generator | None = None) -> None:
        self.params = params
        p = params
        self._pool = NormalPool(rng)
        # draws in a fixed order so the same seed gives the same chip
        # typed: ``tolist()`` is Any (docs/dev/compiled.md, the rules)
        g: list[float] = rng.standard_normal(3 + 3 + 6 + 3 + 3).tolist()
        if unit_rng is not None:
            # the properties fixed when the chip was made (scale, cross-axis, bias tempco)
            # come from the unit's stream: the same physical robot on every run; the
            # turn-on bias and the bias wander stay per power-up (docs/sensors.md)
            g[3:15] = unit_rng.standard_normal(12).tolist()
        self.bias: list[float] = [p.bias[i] + p.bias_sigma * g[i] for i in range(3)]
        scale: list[float] = [p.scale_error[i] + p.scale_sigma * g[3 + i] for i in range(3)]
        c: list[float] = [p.cross_axis_sigma * v for v in g[6:12]]
        self.matrix: list[list[float]] = [
            [1.0 + scale[0], c[0], c[1]],
            [c[2], 1.0 + scale[1], c[3]],
            [c[4], c[5], 1.0 + scale[2]],
        ]
        self.bias_tempco: list[float] = [p.bias_tempco[i] + p.bias_tempco_sigma * g[12 + i]
                                         for i in range(3)]
        # Gauss-Markov state starts in its stationary distribution
        # as three fields (``gm`` is their list): every sample steps them
        self._gm0 = p.bias_instability * g[15]
        self._gm1 = p.bias_instability * g[16]
        self._gm2 = p.bias_instability * g[17]
        self._t_last_ns = 0  # the latest sample's instant, once _has_t_last
        self._has_t_last = False
        # demand-driven sampling: the deferred samples not yet computed (``defer``), as runs
        # of equal intervals (the samples come at the output rate): the first one's instant,
        # then (interval, count) pairs - a chip nobody reads keeps a few numbers, draws nothing
        self._pend_n = 0        # pending samples
        self._pend_t0 = 0       # the first one's instant
        self._pend_last = 0     # the latest one's instant
        self._run_dt = 0        # the current run: its interval and count (typed fields)
        self._run_n = 0
        self._pend_runs: list[int] = []  # the closed runs, flat: interval ns, count, ...
        # the latest deferred sample's inputs (x, y, z, temp_c, t_ns), none while _pin_t_ns < 0
        # (instants are >= 0)
        self._pin_x = 0.0
        self._pin_y = 0.0
        self._pin_z = 0.0
        self._pin_temp_c = 0.0
        self._pin_t_ns = -1
        # the latest sample's value
        self._lx = 0.0
        self._ly = 0.0
        self._lz = 0.0
        self.max_pending = _MAX_PENDING
        # the Gauss-Markov step's decay and drive for the last (interval, tau, sigma)
        self._gm_dt_ns = -1  # no interval yet
        self._gm_tau_s = 0.0
        self._gm_sigma = 0.0
        self._gm_a = 0.0
        self._gm_s = 0.0
        self.noise_sigma = self.params.noise_density
        self._frozen = False
        self._frozen_value: tuple[float, float, float] | None = None

    @property
    def gm(self) -> list[float]:
        """The Gauss-Markov bias state per axis (a copy)."""
        return [self._gm0, self._gm1, self._gm2]

    @gm.setter
    def gm(self, value: list[float]) -> None:
        self._gm0, self._gm1, self._gm2 = value[0], value[1], value[2]

    def set_bandwidth(self, bandwidth_hz: float) -> None:
        """White-noise bandwidth of the chip's current output rate/filter."""
        self.settle()  # the samples already taken had the old bandwidth's noise
        self.noise_sigma = self.params.noise_density * math.sqrt(max(bandwidth_hz, 0.0))

    def add_bias(self, step: tuple[float, float, float] | list[float]) -> None:
        """Fault injection: a step in the fixed bias, per axis, in the measured unit."""
        self.settle()  # the samples already taken keep the old bias
        self.bias = [self.bias[i] + step[i] for i in range(3)]

    def freeze(self, frozen: bool) -> None:
        """Fault injection (a hung ADC): while frozen, every measurement repeats the first one
        taken after the freeze, and the error processes do not advance."""
        self.settle()
        self._frozen = frozen
        self._frozen_value = None

    def measure(self, x: float, y: float, z: float, temp_c: float, t_ns: int) -> tuple[float, float, float]:
        if self._pend_n or self._pin_t_ns >= 0:
            self.settle()
        if self._frozen:
            fv = self._frozen_value
            if fv is None:
                fv = self._frozen_value = self._measure(x, y, z, temp_c, t_ns)
            self._lx, self._ly, self._lz = fv
            return fv
        return self._measure(x, y, z, temp_c, t_ns)

    # -- demand-driven sampling (docs/sensors.md) -------------------------------------
    def defer(self, x: float, y: float, z: float, temp_c: float, t_ns: int) -> None:
        """``measure`` now, its value computed when ``settle`` asks for it.

        Only the inputs of the latest sample are kept; an earlier deferred sample that
        was never asked for is replayed without its output (its draws and bias step
        are all a later sample depends on), so the values are those of ``measure``
        called sample by sample, bit for bit.
        """
        if self._frozen:  # a frozen chip's value is fixed at its first sample: take it now
            self.measure(x, y, z, temp_c, t_ns)
            return
        if self._pin_t_ns >= 0:
            self._add_pending(self._pin_t_ns)
        self._pin_x = x
        self._pin_y = y
        self._pin_z = z
        self._pin_temp_c = temp_c
        self._pin_t_ns = t_ns

    def settle(self) -> tuple[float, float, float]:
        """The value of the latest sample (``measure``d or ``defer``red), every sample computed."""
        if self._pend_n:
            self._catch_up()
        t_ns = self._pin_t_ns
        if t_ns >= 0:
            self._pin_t_ns = -1
            self._measure(self._pin_x, self._pin_y, self._pin_z, self._pin_temp_c, t_ns)
        return self._lx, self._ly, self._lz

    def _add_pending(self, t_ns: int) -> None:
        """Queue the sample at ``t_ns`` (an earlier deferred one nobody asked for)."""
        if self._pend_n == 0:
            self._pend_t0 = t_ns
        else:
            dt = t_ns - self._pend_last
            if dt == self._run_dt and self._run_n:
                self._run_n += 1
            else:
                if self._run_n:
                    self._pend_runs.append(self._run_dt)
                    self._pend_runs.append(self._run_n)
                self._run_dt = dt
                self._run_n = 1
        self._pend_last = t_ns
        self._pend_n += 1
        if len(self._pend_runs) >= 2 * self.max_pending:
            self._catch_up()  # bounded memory; the same work as measuring them

    def _catch_up(self) -> None:
        """Every pending sample's bias step and draws, in order, as ``measure`` would take them."""
        if not self._pend_n:
            return
        t_ns = self._pend_t0
        self._skip_sample(t_ns)
        runs = self._pend_runs
        for j in range(0, len(runs), 2):
            dt = runs[j]
            for _ in range(runs[j + 1]):
                t_ns += dt
                self._skip_sample(t_ns)
        dt = self._run_dt
        for _ in range(self._run_n):
            t_ns += dt
            self._skip_sample(t_ns)
        runs.clear()
        self._run_n = 0
        self._pend_n = 0

    def _skip_sample(self, t_ns: int) -> None:
        self._step_bias(t_ns)
        if self.noise_sigma > 0.0:
            self._pool.skip(3)  # the white noise of a sample nobody read

    def _step_bias(self, t_ns: int) -> None:
        """One sample's step of the Gauss-Markov bias (its draws first, as in ``_measure``)."""
        p = self.params
        if p.bias_instability > 0.0:
            if self._has_t_last and t_ns > self._t_last_ns:
                # samples come at the output rate: the step's decay and drive repeat, so
                # they are kept for the last (interval, tau, sigma) instead of exp + sqrt
                dt_ns = t_ns - self._t_last_ns
                tau_s = p.bias_tau_s
                sigma = p.bias_instability
                if dt_ns == self._gm_dt_ns and tau_s == self._gm_tau_s and sigma == self._gm_sigma:
                    a = self._gm_a
                    s = self._gm_s
                else:
                    dt = dt_ns * 1e-9
                    a = math.exp(-dt / tau_s)
                    s = sigma * math.sqrt(1.0 - a * a)
                    self._gm_dt_ns, self._gm_tau_s, self._gm_sigma = dt_ns, tau_s, sigma
                    self._gm_a, self._gm_s = a, s
                n0, n1, n2 = self._pool.take3()
                self._gm0 = a * self._gm0 + s * n0
                self._gm1 = a * self._gm1 + s * n1
                self._gm2 = a * self._gm2 + s * n2
        self._t_last_ns = t_ns
        self._has_t_last = True

    def _measure(self, x: float, y: float, z: float, temp_c: float, t_ns: int) -> tuple[float, float, float]:
        self._step_bias(t_ns)
        p = self.params
        dT = temp_c - p.t_ref_c
        sf = 1.0 + p.scale_tempco * dT
        m = self.matrix
        b = self.bias
        bt = self.bias_tempco
        ns = self.noise_sigma
        ox = sf * (m[0][0] * x + m[0][1] * y + m[0][2] * z) + b[0] + bt[0] * dT + self._gm0
        oy = sf * (m[1][0] * x + m[1][1] * y + m[1][2] * z) + b[1] + bt[1] * dT + self._gm1
        oz = sf * (m[2][0] * x + m[2][1] * y + m[2][2] * z) + b[2] + bt[2] * dT + self._gm2
        if ns > 0.0:
            n0, n1, n2 = self._pool.take3()
            ox += ns * n0
            oy += ns * n1
            oz += ns * n2
        self._lx = ox
        self._ly = oy
        self._lz = oz
        return ox, oy, oz


def quantise(value: float, lsb: float, lo: int, hi: int) -> int:
    """Round to the nearest LSB and saturate to the output code range."""
    n = math.floor(value / lsb + 0.5)
    return lo if n < lo else hi if n > hi else n
