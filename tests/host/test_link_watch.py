"""LinkWatch: the host's link events since the last look, as the recording reads them."""

from __future__ import annotations

import pytest

import protocol
from host.errors import NoAcknowledge
from host.link.watch import LinkWatch
from tests.host.emu_helpers import make_emulator, make_robot


def _watch():
    robot = make_robot(make_emulator(seed=3))
    return robot, LinkWatch({"motor": robot.motor, "sensor": robot.sensors})


def test_nothing_new_is_no_event():
    _robot, watch = _watch()
    assert not watch.changed()
    assert watch.events() == []


def test_each_grown_counter_is_one_event_in_order():
    robot, watch = _watch()
    robot.motor.client.stats.nacks += 2
    robot.motor.client.stats.rereads += 1
    robot.sensors.rules.reboots += 1
    assert watch.changed()
    assert watch.events() == [("motor", "rereads", 1, 1), ("motor", "nacks", 2, 2),
                              ("sensor", "reboots", 1, 1)]
    assert not watch.changed() and watch.events() == []  # seen
    robot.motor.client.stats.nacks += 1
    assert watch.events() == [("motor", "nacks", 1, 3)]


def test_counters_before_the_watch_are_not_events():
    robot = make_robot(make_emulator(seed=3))
    robot.motor.client.stats.resends = 4
    watch = LinkWatch({"motor": robot.motor})
    assert not watch.changed()


def test_a_real_nack_is_seen():
    emu = make_emulator(seed=3)
    robot = make_robot(emu)
    watch = LinkWatch({"motor": robot.motor})
    emu.run_for(0.3)
    emu.faults.apply("nack", {"address": protocol.MODULE_ADDRESS[protocol.Module.MOTOR],
                              "start_s": emu.clock.now()})
    with pytest.raises(NoAcknowledge):
        robot.motor.identify()
    stats = robot.motor.client.stats
    events = watch.events()
    assert stats.nacks > 0 and ("motor", "nacks", stats.nacks, stats.nacks) in events
    for module, key, n, total in events:  # every event as the counters say
        assert module == "motor" and n == total == getattr(stats, key) > 0


def test_the_watch_is_told_as_a_counter_grows_until_closed():
    """``on_count``: the host tells the watch (``LinkStats.count``, the rules' reboot count),
    so an observer looks only after something grew."""
    emu = make_emulator(seed=3)
    robot = make_robot(emu)
    told = []
    watch = LinkWatch({"motor": robot.motor, "sensor": robot.sensors},
                      on_count=lambda: told.append(1))
    robot.motor.client.stats.count("rereads")
    assert told == [1] and watch.events() == [("motor", "rereads", 1, 1)]
    for fn in robot.sensors.rules.watchers:  # what the rules do when a reboot is seen
        fn()
    assert told == [1, 1]
    emu.run_for(0.3)
    emu.faults.apply("nack", {"address": protocol.MODULE_ADDRESS[protocol.Module.MOTOR],
                              "start_s": emu.clock.now()})
    with pytest.raises(NoAcknowledge):
        robot.motor.identify()
    assert len(told) == 2 + robot.motor.client.stats.nacks
    watch.close()
    robot.motor.client.stats.count("resends")
    assert len(told) == 2 + robot.motor.client.stats.nacks  # closed: told no more
    assert robot.motor.client.stats.resends == 1


def test_stats_of_a_watched_link_print_without_their_watchers():
    robot = make_robot(make_emulator(seed=3))
    LinkWatch({"motor": robot.motor}, on_count=lambda: None)
    assert "watchers" not in robot.motor.client.stats.as_dict()
