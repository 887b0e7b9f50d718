"""NormalPool: every way of drawing gives the Generator's own sequence, in order."""

from __future__ import annotations

import numpy as np
import pytest

from emulator.noise import _BLOCK, NormalPool


def _reference(n: int) -> list[float]:
    return np.random.Generator(np.random.PCG64(7)).standard_normal(n).tolist()


def test_take_and_take3_follow_the_generator_across_blocks() -> None:
    pool = NormalPool(np.random.Generator(np.random.PCG64(7)))
    got = [pool.take()]
    while len(got) < 2 * _BLOCK + 5:
        got.extend(pool.take3())
    assert got == _reference(len(got))


@pytest.mark.parametrize("skips", [[3], [1, 2, 3], [_BLOCK - 1, 3], [_BLOCK, 1], [2 * _BLOCK + 3], [0, 5]])
def test_skip_passes_over_what_take_would_have_given(skips: list[int]) -> None:
    pool = NormalPool(np.random.Generator(np.random.PCG64(7)))
    ref = _reference(3 * _BLOCK + 64)
    pos = 0
    for n in skips:
        pool.skip(n)
        pos += n
        assert pool.take() == ref[pos]
        pos += 1
