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
