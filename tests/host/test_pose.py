from __future__ import annotations

import math

import pytest

from host.localization import OdometryStep, PoseEstimator, PoseMethod, Segment

STILL = OdometryStep(0.0, 0.0)
UP = (0.0, 0.0, 1.0)


def _turn(est: PoseEstimator, rate_rad_s: float, ticks: int, odo: OdometryStep = STILL) -> None:
    for _ in range(ticks):
        est.update(odo, (0.0, 0.0, rate_rad_s), UP, 0.01)


def test_thesis_turn_uses_scaled_filter_yaw_not_odometry() -> None:
    est = PoseEstimator(PoseMethod.THESIS, correction_factor=1.04)
    est.begin_segment(Segment.TURN)
    # wheels claim a large rotation; the gyro says 0.5 rad
    _turn(est, 0.5, 100, OdometryStep(-3.0, 3.0))
    assert est.heading_rad == pytest.approx(0.5 * 1.04, rel=1e-3)


def test_thesis_straight_uses_odometry_and_ignores_gyro() -> None:
    est = PoseEstimator(PoseMethod.THESIS)
    est.begin_segment(Segment.STRAIGHT)
    _turn(est, 0.3, 100, OdometryStep(1.0, 1.0))  # gyro drift must not bend the path
    assert est.heading_rad == 0.0
    assert (est.x_mm, est.y_mm) == pytest.approx((100.0, 0.0))


def test_thesis_restarts_filter_before_each_turn() -> None:
    est = PoseEstimator(PoseMethod.THESIS, correction_factor=1.0)
    est.begin_segment(Segment.TURN)
    _turn(est, math.pi / 2, 100)
    est.begin_segment(Segment.STRAIGHT)
    _turn(est, 0.2, 50)  # the filter integrates this, the pose does not
    est.begin_segment(Segment.TURN)
    _turn(est, math.pi / 2, 100)
    assert est.heading_rad == pytest.approx(math.pi, rel=1e-3)


def test_turn_beyond_half_circle_is_unwrapped() -> None:
    est = PoseEstimator(PoseMethod.THESIS, correction_factor=1.0)
    est.begin_segment(Segment.TURN)
    _turn(est, math.pi, 150)  # 1.5 pi
    assert est.heading_rad == pytest.approx(1.5 * math.pi, rel=1e-3)
    assert est.pose.heading_rad == pytest.approx(-0.5 * math.pi, rel=1e-3)


def test_fusion_uses_filter_yaw_on_straight_lines_too() -> None:
    est = PoseEstimator(PoseMethod.FUSION, correction_factor=1.0)
    est.begin_segment(Segment.STRAIGHT)
    _turn(est, 0.3, 100, OdometryStep(1.0, 1.0))
    assert est.heading_rad == pytest.approx(0.3, rel=1e-3)
    # it moved along the turning heading, so y is positive
    assert est.y_mm > 10.0


@pytest.mark.parametrize("bad", ["odometry", ""])
def test_unknown_method(bad: str) -> None:
    with pytest.raises(ValueError):
        PoseEstimator(bad)
