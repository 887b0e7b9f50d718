from __future__ import annotations

import math

import numpy as np
import pytest

from host.localization import Madgwick

ahrs_filters = pytest.importorskip("ahrs.filters", reason="PyPI package 'ahrs' (test dependency)")


def _random_imu(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    gyr = rng.normal(0.0, 1.0, (n, 3))
    acc = rng.normal(0.0, 2.0, (n, 3)) + np.array([0.0, 0.0, 9.81])
    return gyr, acc


@pytest.mark.parametrize(
    ("beta", "rate_hz", "seed"),
    [(0.2, 100.0, 1), (0.033, 100.0, 2), (1.0, 50.0, 3), (0.2, 400.0, 4)],
)
def test_matches_ahrs_step_by_step(beta: float, rate_hz: float, seed: int) -> None:
    gyr, acc = _random_imu(seed, 2000)
    ref = ahrs_filters.Madgwick(gain=beta, frequency=rate_hz)
    ours = Madgwick(beta=beta, sample_rate_hz=rate_hz)
    q_ref = np.array([1.0, 0.0, 0.0, 0.0])
    worst = 0.0
    for g, a in zip(gyr, acc, strict=True):
        # one step from the same state, then each continues from its own output
        q_prev = np.asarray(ours.quaternion, dtype=float)
        one = np.asarray(ref.updateIMU(q_prev, g, a), dtype=float).reshape(4)
        q_ref = np.asarray(ref.updateIMU(q_ref, g, a), dtype=float).reshape(4)
        q = np.array(ours.update(tuple(g), tuple(a)))
        worst = max(worst, float(np.max(np.abs(q - one))), float(np.max(np.abs(q - q_ref))))
    assert worst < 1e-9


@pytest.mark.parametrize("gz", [0.5, -0.5])
def test_positive_z_rate_increases_yaw(gz: float) -> None:
    f = Madgwick(beta=0.2, sample_rate_hz=100.0)
    for _ in range(100):
        f.update((0.0, 0.0, gz), (0.0, 0.0, 1.0))
    assert f.yaw_rad == pytest.approx(gz * 1.0, rel=1e-4)
    w, x, y, z = f.quaternion
    assert math.isclose(w * w + x * x + y * y + z * z, 1.0, rel_tol=1e-12)


def test_zero_accel_skips_correction_and_reset_restarts() -> None:
    f = Madgwick()
    f.update((0.1, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert f.roll_rad == pytest.approx(0.1 / 100.0, rel=1e-6)
    f.reset()
    assert f.quaternion == (1.0, 0.0, 0.0, 0.0)


def test_accel_pulls_tilt_back() -> None:
    f = Madgwick(beta=0.2, quaternion=(math.cos(0.1), math.sin(0.1), 0.0, 0.0))
    for _ in range(300):
        f.update((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    assert abs(f.roll_rad) < 0.01


@pytest.mark.parametrize(("kwargs"), [{"sample_rate_hz": 0.0}, {"beta": -0.1}])
def test_bad_parameters(kwargs: dict[str, float]) -> None:
    with pytest.raises(ValueError):
        Madgwick(**kwargs)
