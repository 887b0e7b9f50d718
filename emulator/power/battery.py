"""Two 3-cell LiPo packs in parallel (hardware.md section 2): OCV(SoC) and internal resistance.

Facts (T): 3S, 2.2 Ah each, two in parallel, 30C; cell 3.7 V nominal, 2.8..4.2 V.
Model (A): both packs identical and balanced, so they act as one 3S 4.4 Ah pack;
the cell OCV curve is a typical LiPo curve; resistance = packs' internal resistance
in parallel plus wiring, fuse and MOSFETs.
"""

from __future__ import annotations

import bisect
from typing import Final

CELLS_SERIES = 3              # (T)
PACKS_PARALLEL = 2            # (T)
PACK_CAPACITY_AH = 2.2        # (T)
PACK_RESISTANCE_OHM = 0.045   # (A) 3 cells x 15 mOhm, a used 30C pack
WIRING_RESISTANCE_OHM = 0.05  # (A) wiring, fuse, connectors, switch MOSFETs

# Typical LiPo cell open-circuit voltage against state of charge (A).
CELL_OCV_TABLE: tuple[tuple[float, float], ...] = (
    (0.00, 3.00), (0.03, 3.30), (0.06, 3.45), (0.10, 3.60), (0.20, 3.70), (0.30, 3.75),
    (0.40, 3.79), (0.50, 3.83), (0.60, 3.87), (0.70, 3.92), (0.80, 4.00), (0.90, 4.08),
    (1.00, 4.20),
)
_SOC: Final[tuple[float, ...]] = tuple(p[0] for p in CELL_OCV_TABLE)
_OCV: Final[tuple[float, ...]] = tuple(p[1] for p in CELL_OCV_TABLE)


def cell_ocv_v(soc: float) -> float:
    if soc <= 0.0:
        return _OCV[0]
    if soc >= 1.0:
        return _OCV[-1]
    return _ocv_in_segment(soc, _segment(soc, 1))


def _segment(soc: float, i: int) -> int:
    """bisect.bisect_right(_SOC, soc) for 0 < soc < 1, searched from the segment ``i`` (1..12):
    the state of charge moves slowly, so a battery keeps its last segment as the start
    (runs every physics step); 0 = _SOC[0] < soc < 1 = _SOC[-1] ends both loops."""
    while i > 1 and _SOC[i - 1] > soc:
        i -= 1
    while _SOC[i] <= soc:
        i += 1
    return i


def _ocv_in_segment(soc: float, i: int) -> float:
    s0, s1 = _SOC[i - 1], _SOC[i]
    v0, v1 = _OCV[i - 1], _OCV[i]
    return v0 + (v1 - v0) * (soc - s0) / (s1 - s0)


def cell_soc(ocv_v: float) -> float:
    if ocv_v <= _OCV[0]:
        return 0.0
    if ocv_v >= _OCV[-1]:
        return 1.0
    i = bisect.bisect_right(_OCV, ocv_v)
    v0, v1 = _OCV[i - 1], _OCV[i]
    s0, s1 = _SOC[i - 1], _SOC[i]
    return s0 + (s1 - s0) * (ocv_v - v0) / (v1 - v0)


class Battery:
    __slots__ = ("cells", "capacity_as", "resistance_ohm", "soc", "_ocv_offset_v",
                 "current_a", "terminal_v", "_ocv_v", "_segment", "_s0", "_s1", "_v0", "_v1")

    def __init__(
        self,
        *,
        soc: float = 0.9,
        cells: int = CELLS_SERIES,
        packs: int = PACKS_PARALLEL,
        pack_capacity_ah: float = PACK_CAPACITY_AH,
        pack_resistance_ohm: float = PACK_RESISTANCE_OHM,
        wiring_resistance_ohm: float = WIRING_RESISTANCE_OHM,
    ) -> None:
        self.cells = cells
        self.capacity_as = pack_capacity_ah * packs * 3600.0
        self.resistance_ohm = pack_resistance_ohm / packs + wiring_resistance_ohm
        self.soc = soc
        # set_ocv may ask for a voltage outside the curve; the rest is kept as an offset
        self._ocv_offset_v = 0.0
        self.current_a = 0.0
        self._segment = 1  # where step() starts looking up the OCV curve
        # that segment's ends (SoC, cell OCV): step() stays in it for thousands of steps
        self._s0 = self._s1 = self._v0 = self._v1 = 0.0
        self._set_segment(1)
        self._ocv_v = self.cells * cell_ocv_v(soc)
        self.terminal_v = self._ocv_v

    @property
    def ocv_v(self) -> float:
        return self._ocv_v

    def set_ocv(self, voltage_v: float) -> None:
        if voltage_v < 0.0:
            raise ValueError(f"battery voltage must not be negative, got {voltage_v} V")
        self.soc = cell_soc(voltage_v / self.cells)
        self._ocv_offset_v = voltage_v - self.cells * cell_ocv_v(self.soc)
        self._ocv_v = voltage_v
        self.terminal_v = voltage_v - self.current_a * self.resistance_ohm

    def _set_segment(self, i: int) -> None:
        self._segment = i
        self._s0, self._s1 = _SOC[i - 1], _SOC[i]
        self._v0, self._v1 = _OCV[i - 1], _OCV[i]

    def step(self, current_a: float, dt_s: float) -> float:
        """Draw ``current_a`` for ``dt_s``; returns the terminal voltage."""
        self.current_a = current_a
        if current_a:
            soc = self.soc - current_a * dt_s / self.capacity_as
            soc = 0.0 if soc < 0.0 else (1.0 if soc > 1.0 else soc)
            self.soc = soc
            if 0.0 < soc < 1.0:  # cell_ocv_v(soc), from the last segment on
                if not self._s0 <= soc < self._s1:  # where _segment() would move on
                    self._set_segment(_segment(soc, self._segment))
                # _ocv_in_segment(soc, self._segment), the same arithmetic
                v0 = self._v0
                s0 = self._s0
                cell_v = v0 + (self._v1 - v0) * (soc - s0) / (self._s1 - s0)
            else:
                cell_v = cell_ocv_v(soc)
            self._ocv_v = self.cells * cell_v + self._ocv_offset_v
        v = self._ocv_v - current_a * self.resistance_ohm
        self.terminal_v = v if v > 0.0 else 0.0
        return self.terminal_v
