import math

import pytest

from emulator.clock import (
    PRIORITY_FIRMWARE,
    PRIORITY_PHYSICS,
    ClockReentryError,
    VirtualClock,
)


def test_sleep_advances_virtual_time():
    clock = VirtualClock()
    clock.sleep(0.25)
    clock.sleep(0.5)
    assert clock.now() == pytest.approx(0.75)
    assert clock.now_ns() == 750_000_000


def test_events_run_in_time_then_priority_then_insertion_order():
    clock = VirtualClock()
    order = []
    clock.schedule_at(0.002, lambda: order.append("late"))
    clock.schedule_at(0.001, lambda: order.append("fw-a"), priority=PRIORITY_FIRMWARE)
    clock.schedule_at(0.001, lambda: order.append("physics"), priority=PRIORITY_PHYSICS)
    clock.schedule_at(0.001, lambda: order.append("fw-b"), priority=PRIORITY_FIRMWARE)
    clock.sleep(0.01)
    assert order == ["physics", "fw-a", "fw-b", "late"]


def test_event_sees_its_own_time():
    clock = VirtualClock()
    seen = []
    clock.schedule_at(0.003, lambda: seen.append(clock.now_ns()))
    clock.sleep(1.0)
    assert seen == [3_000_000]


def test_schedule_every_and_cancel():
    clock = VirtualClock()
    ticks = []
    ev = clock.schedule_every(0.01, lambda: ticks.append(clock.now_ns()))
    clock.sleep(0.035)
    assert ticks == [10_000_000, 20_000_000, 30_000_000]
    ev.cancel()
    clock.sleep(0.1)
    assert len(ticks) == 3


def test_schedule_every_with_start():
    clock = VirtualClock()
    ticks = []
    clock.schedule_every(0.01, lambda: ticks.append(clock.now_ns()), start_s=0.0)
    clock.sleep(0.02)
    assert ticks == [0, 10_000_000, 20_000_000]


def test_an_event_may_not_advance_the_clock():
    clock = VirtualClock()
    clock.schedule_at(0.001, lambda: clock.sleep(0.001))
    with pytest.raises(ClockReentryError):
        clock.sleep(0.01)


@pytest.mark.parametrize(
    "call",
    [
        lambda c: c.sleep(-1.0),
        lambda c: c.schedule_every(0.0, lambda: None),
        lambda c: c.advance_to_ns(-5),
    ],
)
def test_bad_times_are_rejected(call):
    clock = VirtualClock()
    with pytest.raises(ValueError):
        call(clock)


def test_scheduling_in_the_past_is_rejected():
    clock = VirtualClock()
    clock.sleep(1.0)
    with pytest.raises(ValueError):
        clock.schedule_at(0.5, lambda: None)


_TIES = [0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 0.49999999999999994, -0.49999999999999994,
         4503599627370495.5, -4503599627370495.5, 4503599627370496.0, 9007199254740993.0,
         1e300, -1e300, 0.0, -0.0, 1e-320, 2.5e-9 * 1e9, 0.1 * 1_000_000_000, 1e9 / 95.0]


@pytest.mark.parametrize("x", _TIES)
def test_round_half_even_is_the_builtin_round(x: float) -> None:
    from emulator.clock import round_half_even
    assert round_half_even(x) == round(x)
    assert type(round_half_even(x)) is int


def test_round_half_even_on_many_values() -> None:
    import random

    from emulator.clock import round_half_even
    rnd = random.Random(4)
    for _ in range(20_000):
        x = rnd.uniform(-1, 1) * 10.0 ** rnd.randint(-12, 18)
        assert round_half_even(x) == round(x), x
        h = math.floor(x) + 0.5  # exact ties
        assert round_half_even(h) == round(h), h


@pytest.mark.parametrize("x", [math.inf, -math.inf, math.nan])
def test_round_half_even_errors_as_the_builtin(x: float) -> None:
    from emulator.clock import round_half_even
    with pytest.raises((OverflowError, ValueError)) as got:
        round_half_even(x)
    with pytest.raises(type(got.value)):
        round(x)
