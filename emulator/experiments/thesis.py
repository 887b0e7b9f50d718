"""Reference results of the real robot (hardware.md section 6, from the thesis's tables 5.4 and 5.5)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class DriftRow:
    t_s: float
    n: int
    beta: float
    dpsi_deg: float


@dataclass(frozen=True)
class StraightRow:
    v_mm_s: float
    s_mm: float
    n: int
    ex_mm: float
    ey_mm: float


# Table 5.4: heading drift of the Madgwick filter at rest, f = 100 Hz, 1000 calibration samples
DRIFT_TABLE: tuple[DriftRow, ...] = (
    DriftRow(30, 20, 0.05, 0.40),
    DriftRow(30, 20, 0.1, 0.32),
    DriftRow(30, 20, 0.5, 0.22),
    DriftRow(30, 20, 0.8, 0.34),
    DriftRow(30, 20, 1.0, 0.47),
    DriftRow(30, 40, 0.1, 0.34),
    DriftRow(30, 40, 0.2, 0.21),
    DriftRow(30, 40, 0.5, 0.31),
    DriftRow(60, 20, 0.1, 0.57),
    DriftRow(60, 20, 0.2, 0.37),
    DriftRow(60, 20, 1.0, 0.62),
    DriftRow(300, 5, 0.1, 3.48),
    DriftRow(300, 5, 0.2, 4.43),
    DriftRow(300, 5, 0.5, 4.84),
    DriftRow(300, 5, 0.8, 5.21),
    DriftRow(600, 5, 0.1, 2.31),
)

# Table 5.5: straight-line driving; ex along track, ey across, final minus commanded
STRAIGHT_TABLE: tuple[StraightRow, ...] = (
    StraightRow(20, 680, 1, 0, 1),
    StraightRow(50, 680, 1, 0, 1),
    StraightRow(50, 680, 2, 0, 1),
    StraightRow(50, 680, 3, 0, 2),
    StraightRow(50, 680, 4, 0, 3),
    StraightRow(50, 680, 6, 0, 3),
    StraightRow(50, 680, 12, -1, 15),
    StraightRow(100, 680, 1, 4, 1),
    StraightRow(100, 680, 4, 0, 3),
    StraightRow(200, 680, 1, 14, 2),
    StraightRow(200, 680, 4, 3, 4),
    StraightRow(50, 200, 1, 0, 1),
    StraightRow(50, 200, 20, -8, 8),
    StraightRow(50, 1500, 6, -7, 10),
    StraightRow(100, 1500, 6, -8, 12),
    StraightRow(20, 200, 20, 0, 2),
    StraightRow(100, 3000, 2, -2, 9),
    StraightRow(200, 3000, 2, -6, 10),
    StraightRow(300, 3000, 2, -8, 17),
    StraightRow(500, 3000, 2, -12, 30),
)

# Goal of the thesis's localization method (hardware.md section 5)
GOAL_WINDOW_S = 10.0
GOAL_HEADING_DEG = 10.0
GOAL_POSITION_M = 0.1
GOAL_MAX_SPEED_M_S = 0.2
