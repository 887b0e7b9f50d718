"""``--record FILE.mcap`` for the commands that drive the host against the emulator.

The emulator-side recording (``emulator.recording``) sees the bus, the truth and
the fault log; this layer adds what only the host knows, taken through
observers and never by patching host code:

- the host's estimate, one pose per tick of its motion loop, from the rig's
  tick observers (``/host/pose`` in the world frame, ``/host/tick`` with the
  error from the truth at that instant);
- link events (re-read, BUSY retry, resend, NACK, module error, retries
  exhausted, reboot recovered) as ``/log`` lines, from the link counters and
  the drivers' reboot counts, checked before every bus message is logged, so
  each event is stamped within one bus message of when it happened.
"""

from __future__ import annotations

import contextlib
import math
import operator
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from emulator.experiments import rig as rig_mod
from emulator.experiments.metrics import wrap_deg
from emulator.recording import EmulatorRecording
from emulator.recording.truth import pose_msg
from host.motion import TickRecord

HOST_POSE_TOPIC = "/host/pose"
HOST_TICK_TOPIC = "/host/tick"
LINK_EVENTS_TOPIC = "/host/link_events"

# LinkStats counter -> the event it counts (docs/host.md); a counter a newer link layer
# lacks reads as 0
LINK_COUNTERS = {
    "rereads": "re-read (response failed its check)",
    "busy_retries": "BUSY, read again",
    "resends": "resend (module saw a corrupted request)",
    "nacks": "NACK (address not acknowledged)",
    "module_errors": "module error",
    "exhausted": "retries exhausted",
}

_EVENT_KEYS = (*LINK_COUNTERS, "reboots")
_STATS = operator.attrgetter(*LINK_COUNTERS)  # of one LinkStats
_DRIVERS = {"motor": "motor", "sensor": "sensors"}  # module -> the HostRig robot's driver

LINK_EVENT = {"title": "robot_fil.LinkEvent", "type": "object", "properties": {
    "module": {"type": "string"}, "event": {"type": "string", "enum": [*LINK_COUNTERS, "reboots"]},
    "count": {"type": "integer", "description": "new events since the last record"},
    "total": {"type": "integer"},
}, "description": "what the host's link layer counted, within one bus message of it"}


class RunRecording:
    """Records one HostRig: everything of ``EmulatorRecording`` plus the host's view."""

    def __init__(self, rig: Any, mcap_path: str | Path | None = None, *,
                 foxglove_port: int | None = None) -> None:
        from emulator.recording import schemas
        from emulator.recording.recorder import messages

        self.rig = rig
        self.session = EmulatorRecording(rig.emu, mcap_path, foxglove_port=foxglove_port)
        rec = self.rec = self.session.rec
        rec.foxglove_channel(HOST_POSE_TOPIC, messages().PoseInFrame)
        rec.json_channel(HOST_TICK_TOPIC, schemas.ESTIMATE)
        rec.json_channel(LINK_EVENTS_TOPIC, LINK_EVENT)
        self.drivers = {name: getattr(rig.robot, attr) for name, attr in _DRIVERS.items()}
        # read before every bus transaction, so from the objects the counters live on (the
        # host sets a driver's client and a client's stats once, in their constructors)
        self._sources = [(drv.client.stats, drv) for drv in self.drivers.values()]
        self._all_seen = self._all_counters()
        self.session.syncs.append(self._link)
        rig.tick_observers.append(self.on_tick)
        self.ticks = 0

    def _all_counters(self) -> list[tuple[int, ...]]:
        """Per driver: its LINK_COUNTERS, then its reboot count (``_EVENT_KEYS``' order)."""
        return [(*_STATS(stats), drv.reboots) for stats, drv in self._sources]

    def _link(self, t_ns: int) -> None:
        now_all = self._all_counters()
        if now_all == self._all_seen:  # the hot path: nothing new
            return
        seen_all, self._all_seen = self._all_seen, now_all
        for name, now, seen in zip(self.drivers, now_all, seen_all, strict=True):
            if now == seen:
                continue
            for key, total, before in zip(_EVENT_KEYS, now, seen, strict=True):
                n = total - before
                if n <= 0:
                    continue
                self.rec.log(LINK_EVENTS_TOPIC, {"module": name, "event": key, "count": n,
                                                 "total": total}, t_ns)
                what = "reboot recovered" if key == "reboots" else LINK_COUNTERS[key]
                self.session.log(t_ns, f"link.{name}",
                                 f"{what}" + (f" x{n}" if n > 1 else "") + f" (total {total})")

    def on_tick(self, tr: TickRecord, world: tuple[float, float, float]) -> None:
        t = self.rig.emu.clock.now_ns()
        self.session.sync(t)
        x, y, h = world
        tx, ty, th = self.rig.truth_pose()
        self.rec.log(HOST_POSE_TOPIC, pose_msg(t, x, y, h), t)
        self.rec.log(HOST_TICK_TOPIC, {
            "line": tr.line, "x_m": x, "y_m": y, "heading_deg": wrap_deg(math.degrees(h)),
            "commanded_speeds_mm_s": list(tr.speeds_mm_s),
            "error_position_m": math.hypot(x - tx, y - ty),
            "error_heading_deg": abs(wrap_deg(math.degrees(h - th))),
        }, t)
        self.ticks += 1

    def close(self) -> None:
        if self.on_tick in self.rig.tick_observers:
            self.rig.tick_observers.remove(self.on_tick)
        self.session.close()


def numbered(path: Path, i: int) -> Path:
    """The file of the ``i``-th run (0-based) of a command that runs several robots."""
    return path if i == 0 else path.with_name(f"{path.stem}-{i + 1}{path.suffix}")


@contextlib.contextmanager
def recording_rigs(path: Path | None) -> Iterator[list[Path]]:
    """Record every HostRig built inside the block: the first to ``path``, the next to
    ``path``-2, -3... (each run has its own virtual time). Yields the files written."""
    files: list[Path] = []
    if path is None:
        yield files
        return
    current: list[RunRecording] = []

    def observe(rig: Any) -> None:
        if current:  # runs are sequential: the previous one is over
            current.pop().close()
        f = numbered(path, len(files))
        current.append(RunRecording(rig, f))
        files.append(f)

    rig_mod.RIG_OBSERVERS.append(observe)
    try:
        yield files
    finally:
        rig_mod.RIG_OBSERVERS.remove(observe)
        while current:
            current.pop().close()
