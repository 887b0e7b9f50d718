import math
import random

import pytest

from emulator.experiments.metrics import Sample, final_error, window_errors
from emulator.experiments.umbmark import UmbmarkRun, umbmark


def test_umbmark_centres_and_emax():
    runs = [UmbmarkRun("cw", 10, 20), UmbmarkRun("cw", 30, 40),
            UmbmarkRun("ccw", -3, 4), UmbmarkRun("ccw", -3, 4)]
    r = umbmark(runs)
    assert r.centre_cw_mm == (20, 30)
    assert r.r_cw_mm == pytest.approx(math.hypot(20, 30))
    assert r.r_ccw_mm == pytest.approx(5.0)
    assert r.e_max_syst_mm == pytest.approx(math.hypot(20, 30))


def test_umbmark_rejects_unknown_direction():
    with pytest.raises(ValueError, match="direction"):
        umbmark([UmbmarkRun("sideways", 0, 0)])


def _track(n, est_heading_rate=0.0, est_scale=1.0):
    # truth drives along x at 0.1 m/s; the estimate drifts in heading / scale
    out = []
    for i in range(n):
        t = i * 1.0
        out.append(Sample(t, 0.1 * t * est_scale, 0.0, est_heading_rate * t, 0.1 * t, 0.0, 0.0))
    return out


@pytest.mark.parametrize(
    "rate, scale, heading_deg, position_m",
    [
        (0.0, 1.0, 0.0, 0.0),
        (math.radians(0.5), 1.0, 5.0, None),  # 0.5 deg/s over 10 s
        (0.0, 1.05, 0.0, 0.05),               # 5 % scale error over 1 m
    ],
)
def test_window_errors(rate, scale, heading_deg, position_m):
    h, p = window_errors(_track(40, rate, scale), 10.0)
    assert h == pytest.approx(heading_deg, abs=1e-9)
    if position_m is not None:
        assert p == pytest.approx(position_m, abs=1e-9)


def test_final_error_wraps_heading():
    s = Sample(0, 1.0, 0.0, math.radians(179), 1.0, 0.3, math.radians(-179))
    pos, head = final_error(s)
    assert pos == pytest.approx(0.3) and head == pytest.approx(2.0)


def _pairwise_worst(samples, span_s):
    # the definition, pair by pair: what window_errors must equal exactly
    worst_h = worst_p = 0.0
    for i, a in enumerate(samples):
        for b in samples[i + 1:]:
            if b.t_s - a.t_s > span_s + 1e-9:
                break
            c, s = math.cos(a.est_heading_rad), math.sin(a.est_heading_rad)
            dx, dy = b.est_x_m - a.est_x_m, b.est_y_m - a.est_y_m
            ex, ey = c * dx + s * dy, -s * dx + c * dy
            c, s = math.cos(a.true_heading_rad), math.sin(a.true_heading_rad)
            dx, dy = b.true_x_m - a.true_x_m, b.true_y_m - a.true_y_m
            tx, ty = c * dx + s * dy, -s * dx + c * dy
            worst_p = max(worst_p, math.hypot(ex - tx, ey - ty))
            dh = (b.est_heading_rad - a.est_heading_rad) - (b.true_heading_rad - a.true_heading_rad)
            worst_h = max(worst_h, abs(math.degrees(math.remainder(dh, 2 * math.pi))))
    return worst_h, worst_p


def _random_walk(seed, n):
    rng = random.Random(seed)
    t = 0.0
    est = [0.0, 0.0, 0.0]
    true = [0.0, 0.0, 0.0]
    out = []
    for _ in range(n):
        t += rng.choice([0.01, 0.04, 0.1, 0.5, 3.0])  # uneven gaps, some wider than a window
        for pose in (est, true):
            pose[0] += rng.gauss(0, 0.1)
            pose[1] += rng.gauss(0, 0.1)
            pose[2] += rng.gauss(0, 2.0)  # headings wrap many times
        out.append(Sample(t, *est, *true))
    return out


@pytest.mark.parametrize("seed, n, span_s", [
    (0, 0, 10.0), (1, 1, 10.0), (2, 2, 10.0), (3, 150, 10.0), (4, 150, 1.0), (5, 150, 0.005),
    (6, 300, 10.0), (7, 300, 0.5),
])
def test_window_errors_equal_the_pairwise_definition(seed, n, span_s):
    samples = _random_walk(seed, n)
    assert window_errors(samples, span_s) == _pairwise_worst(samples, span_s)
