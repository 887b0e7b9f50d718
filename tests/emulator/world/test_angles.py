"""The heading wrap and the degree/radian factors the hot paths use."""

from __future__ import annotations

import math

import numpy as np
import pytest

from emulator.world.angles import DEG_PER_RAD, RAD_PER_DEG, wrap_deg

# spread over many magnitudes and both signs, with the edges of the wrap
VALUES = [0.0, -0.0, 1e-300, 1e-9, 0.5, 1.0, math.pi, 179.999, 180.0, 180.0001, 359.0, 360.0,
          540.0, 1e6, 12345.678] + list(np.random.default_rng(7).normal(0.0, 1e3, 500))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_factors_give_the_bits_of_math_degrees_and_radians(sign):
    for v in VALUES:
        x = sign * float(v)
        assert x * DEG_PER_RAD == math.degrees(x)
        assert x * RAD_PER_DEG == math.radians(x)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_wrap_is_math_s_own_formula(sign):
    for v in VALUES:
        a = sign * float(v)
        assert wrap_deg(a) == math.degrees(math.remainder(math.radians(a), 2 * math.pi))


@pytest.mark.parametrize(("a_deg", "wrapped"), [
    (0.0, 0.0), (190.0, -170.0), (-190.0, 170.0), (720.0, 0.0), (359.0, -1.0), (45.0, 45.0),
])
def test_a_heading_wraps_into_plus_minus_180(a_deg, wrapped):
    assert wrap_deg(a_deg) == pytest.approx(wrapped, abs=1e-9)
