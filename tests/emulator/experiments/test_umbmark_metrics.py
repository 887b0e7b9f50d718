import math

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
