"""InertialModel.defer/settle: a deferred sample is computed, when asked, bit for bit as
``measure`` computes it sample by sample, whatever faults and rate changes come between."""

from __future__ import annotations

import random

import numpy as np
import pytest

from emulator.sensors.inertial import InertialModel
from emulator.sensors.params import InertialParams, L3GD20Params, LIS3DHParams, MAX21000Params


def _script(seed: int, n: int) -> list[tuple[str, float]]:
    """Random sample times and interruptions: reads, freezes, bias steps, rate changes."""
    rnd = random.Random(seed)
    ops: list[tuple[str, float]] = []
    for _ in range(n):
        r = rnd.random()
        op = ("read" if r < 0.1 else "freeze" if r < 0.13 else "thaw" if r < 0.16
              else "bias" if r < 0.18 else "rate" if r < 0.2 else "sample")
        ops.append((op, rnd.uniform(-1.0, 1.0)))
    return ops


@pytest.mark.parametrize("params", [LIS3DHParams(), L3GD20Params(), MAX21000Params()],
                         ids=["lis3dh", "l3gd20", "max21000"])
@pytest.mark.parametrize("seed", [1, 2])
def test_deferred_samples_equal_eager_ones(params: InertialParams, seed: int) -> None:
    eager = InertialModel(params, np.random.default_rng(seed))
    lazy = InertialModel(params, np.random.default_rng(seed))
    lazy.max_pending = 7  # the bounded catch-up runs too
    t_ns = 0
    seen_e: list[tuple[float, float, float]] = []
    seen_l: list[tuple[float, float, float]] = []
    last_e = (0.0, 0.0, 0.0)
    for op, v in _script(seed, 600):
        if op == "sample":
            t_ns += random.Random(t_ns).choice((10_000_000, 10_000_000, 20_000_000, 5_263_158))
            x, y, z, temp = v, 2 * v, 3 * v - 1, 25.0 + 10 * v
            last_e = eager.measure(x, y, z, temp, t_ns)
            lazy.defer(x, y, z, temp, t_ns)
        elif op == "read":
            seen_e.append(last_e)
            seen_l.append(lazy.settle())
        else:
            for m in (eager, lazy):
                if op in ("freeze", "thaw"):
                    m.freeze(op == "freeze")
                elif op == "bias":
                    m.add_bias((v, 0.0, -v))
                else:
                    m.set_bandwidth(50.0 + 50 * v)
    seen_e.append(last_e)
    seen_l.append(lazy.settle())
    assert len(seen_l) > 40
    assert seen_l == seen_e
    assert lazy.gm == eager.gm


@pytest.mark.parametrize("params", [LIS3DHParams(), L3GD20Params()], ids=["lis3dh", "l3gd20"])
def test_a_long_unread_stretch_replays_exactly(params: InertialParams) -> None:
    """Thousands of samples nobody reads, at the output rate with the odd late one, then a read:
    the value is the one ``measure`` gives after measuring every sample."""
    eager = InertialModel(params, np.random.default_rng(5))
    lazy = InertialModel(params, np.random.default_rng(5))
    t_ns = 0
    for n in range(3000):
        t_ns += 20_000_000 if n % 19 == 0 else 10_000_000
        eager.measure(0.1, -0.2, 1.0, 30.0, t_ns)
        lazy.defer(0.1, -0.2, 1.0, 30.0, t_ns)
    last = eager.measure(0.3, 0.2, 0.9, 31.0, t_ns + 10_000_000)
    lazy.defer(0.3, 0.2, 0.9, 31.0, t_ns + 10_000_000)
    assert lazy.settle() == last
    assert lazy.gm == eager.gm
