from __future__ import annotations

import math

import pytest

from host.localization import WheelOdometry, arc_displacement, count_delta
from host.robot_constants import ENCODER_COUNTS_PER_REV, TRACK_MM, WHEEL_DIAMETER_MM

I32_MAX = 2**31 - 1
I32_MIN = -(2**31)


@pytest.mark.parametrize(
    ("new", "old", "delta"),
    [
        (10, 0, 10),
        (0, 10, -10),
        (I32_MIN, I32_MAX, 1),  # forward across the wrap
        (I32_MAX, I32_MIN, -1),  # backward across the wrap
        (I32_MIN + 99, I32_MAX - 100, 200),
        (-5, 5, -10),
    ],
)
def test_count_delta(new: int, old: int, delta: int) -> None:
    assert count_delta(new, old) == delta


def test_one_revolution_straight() -> None:
    o = WheelOdometry()
    o.step([0, 0, 0, 0])
    n = ENCODER_COUNTS_PER_REV
    st = o.step([n, n, n, n])
    assert st.centre_mm == pytest.approx(math.pi * WHEEL_DIAMETER_MM)
    assert (o.x_mm, o.y_mm, o.heading_rad) == pytest.approx((math.pi * 114.0, 0.0, 0.0))


def test_straight_across_counter_wrap() -> None:
    o = WheelOdometry()
    start = I32_MAX - 1000
    o.step([start] * 4)
    o.step([I32_MIN + 1000] * 4)  # 2001 counts forward
    assert o.x_mm == pytest.approx(2001 * o.mm_per_count)


def test_spin_in_place() -> None:
    o = WheelOdometry()
    o.step([0, 0, 0, 0])
    # right side travels +s, left -s: heading change 2 s / track
    s_counts = 1000
    o.step([-s_counts, -s_counts, s_counts, s_counts])
    s_mm = s_counts * o.mm_per_count
    assert o.heading_rad == pytest.approx(2 * s_mm / TRACK_MM)
    assert math.hypot(o.x_mm, o.y_mm) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("steps", [1, 7, 100])
def test_exact_arc_quarter_circle(steps: int) -> None:
    # a quarter circle of radius R to the left ends at (R, R) whatever the step count
    r = 500.0
    x = y = h = 0.0
    ds = r * math.pi / 2 / steps
    for _ in range(steps):
        dx, dy = arc_displacement(ds, ds / r, h)
        x, y, h = x + dx, y + dy, h + ds / r
    assert (x, y) == pytest.approx((r, r), abs=1e-9)


def test_epoch_change_rebaselines() -> None:
    o = WheelOdometry()
    o.step([100] * 4, epoch=1)
    o.step([200] * 4, epoch=1)
    st = o.step([5] * 4, epoch=2)  # controller rebooted, counts restarted near zero
    assert st.centre_mm == 0.0
    assert o.x_mm == pytest.approx(100 * o.mm_per_count)


def test_wrong_count_length() -> None:
    with pytest.raises(ValueError):
        WheelOdometry().step([1, 2, 3])
