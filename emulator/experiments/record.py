"""``--record FILE.mcap`` for the commands that drive the host against the emulator.

The emulator-side recording (``emulator.recording``) sees the bus, the truth and
the fault log; this layer adds what only the host knows, taken through
observers and never by patching host code:

- the host's estimate, one pose per tick of its motion loop, from the rig's
  tick observers (``/host/pose`` in the world frame, ``/host/tick`` with the
  error from the truth at that instant);
- link events (re-read, BUSY retry, resend, NACK, module error, retries
  exhausted, reboot recovered) as ``/log`` lines, from the link counters and
  the drivers' reboot counts (``host.link.watch``), checked before every bus
  transaction is recorded, so each event is stamped within one transaction of
  when it happened.
"""

from __future__ import annotations

import contextlib
import weakref
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from emulator.experiments import rig as rig_mod
from emulator.recording import EmulatorRecording
from emulator.recording.estimate import HOST_POSE_TOPIC, HOST_TICK_TOPIC, EstimateTicks
from emulator.recording.topics import ESTIMATE_TOPICS, LOG_TOPIC, recording_topics, wanted
from host.link.watch import EVENTS, LinkWatch

__all__ = ["HOST_POSE_TOPIC", "HOST_TICK_TOPIC", "LINK_EVENTS_TOPIC", "RunRecording",
           "numbered", "recording_of", "recording_rigs", "run_topics"]

LINK_EVENTS_TOPIC = "/host/link_events"


def run_topics() -> list[str]:
    """Every topic a run's recording can have (what ``--record-topics`` chooses from)."""
    return recording_topics([LINK_EVENTS_TOPIC])


# the recording of each HostRig being recorded (``--capture`` then shares its log of the bus)
_RECORDINGS: weakref.WeakKeyDictionary[Any, RunRecording] = weakref.WeakKeyDictionary()


def recording_of(rig: Any) -> RunRecording | None:
    """The recording of ``rig``, while it is recorded."""
    return _RECORDINGS.get(rig)

# LinkStats counter -> the event it counts (docs/host.md); host.link.watch.EVENTS in order
LINK_COUNTERS = {
    "rereads": "re-read (response failed its check)",
    "busy_retries": "BUSY, read again",
    "resends": "resend (module saw a corrupted request)",
    "nacks": "NACK (address not acknowledged)",
    "module_errors": "module error",
    "exhausted": "retries exhausted",
}

_DRIVERS = {"motor": "motor", "sensor": "sensors"}  # module -> the HostRig robot's driver

LINK_EVENT = {"title": "robot_fil.LinkEvent", "type": "object", "properties": {
    "module": {"type": "string"}, "event": {"type": "string", "enum": list(EVENTS)},
    "count": {"type": "integer", "description": "new events since the last record"},
    "total": {"type": "integer"},
}, "description": "what the host's link layer counted, within one bus transaction of it"}


class RunRecording:
    """Records one HostRig: everything of ``EmulatorRecording`` plus the host's view."""

    def __init__(self, rig: Any, mcap_path: str | Path | None = None, *,
                 foxglove_port: int | None = None, worker: bool | None = None,
                 topics: frozenset[str] | None = None) -> None:
        """``topics``: the topics kept (None: all; ``run_topics()`` names them)."""
        self.rig = rig
        self.session = EmulatorRecording(rig.emu, mcap_path, foxglove_port=foxglove_port,
                                         worker=worker, topics=topics)
        feed = self.feed = self.session.feed
        self.estimate: EstimateTicks | None = None
        self.on_tick: Any = None
        if wanted(topics, ESTIMATE_TOPICS):
            self.estimate = EstimateTicks(self.session)
            self.on_tick = self.estimate.on_tick
            rig.tick_observers.append(self.on_tick)
        self.links: LinkWatch | None = None
        if wanted(topics, (LINK_EVENTS_TOPIC, LOG_TOPIC)):
            feed.json_channel(LINK_EVENTS_TOPIC, LINK_EVENT)
            # told as a counter grows: the next bus transaction syncs, and logs the events
            self.links = LinkWatch(
                {name: getattr(rig.robot, attr) for name, attr in _DRIVERS.items()},
                on_change=self._link, on_count=self.session.sync_soon)
            self.session.syncs.append(self.links.check)
        _RECORDINGS[rig] = self
        feed.flush()  # the host's channels, for a live viewer

    def _link(self, t_ns: int) -> None:
        assert self.links is not None
        for name, key, n, total in self.links.events():
            self.feed.log(LINK_EVENTS_TOPIC, {"module": name, "event": key, "count": n,
                                              "total": total}, t_ns)
            what = "reboot recovered" if key == "reboots" else LINK_COUNTERS[key]
            self.session.log(t_ns, f"link.{name}",
                             f"{what}" + (f" x{n}" if n > 1 else "") + f" (total {total})")

    @property
    def ticks(self) -> int:
        return 0 if self.estimate is None else self.estimate.ticks

    def capture(self, path: Path) -> Any:
        """``--capture path`` written from this recording's log of the bus
        (``EmulatorRecording.capture``)."""
        return self.session.capture(path)

    def close(self) -> None:
        _RECORDINGS.pop(self.rig, None)
        if self.on_tick is not None and self.on_tick in self.rig.tick_observers:
            self.rig.tick_observers.remove(self.on_tick)
        self.session.close()
        if self.links is not None:
            self.links.close()


def numbered(path: Path, i: int) -> Path:
    """The file of the ``i``-th run (0-based) of a command that runs several robots."""
    return path if i == 0 else path.with_name(f"{path.stem}-{i + 1}{path.suffix}")


@contextlib.contextmanager
def recording_rigs(path: Path | None,
                   topics: frozenset[str] | None = None) -> Iterator[list[Path]]:
    """Record every HostRig built inside the block: the first to ``path``, the next to
    ``path``-2, -3... (each run has its own virtual time); ``topics``: the topics kept
    (None: all). Yields the files written."""
    files: list[Path] = []
    if path is None:
        yield files
        return
    current: list[RunRecording] = []

    def observe(rig: Any) -> None:
        if current:  # runs are sequential: the previous one is over
            current.pop().close()
        f = numbered(path, len(files))
        current.append(RunRecording(rig, f, topics=topics))
        files.append(f)

    rig_mod.RIG_OBSERVERS.append(observe)
    try:
        yield files
    finally:
        rig_mod.RIG_OBSERVERS.remove(observe)
        while current:
            current.pop().close()
