"""The host's estimate in a recording: one pose and one ``/host/tick`` record per tick.

The layer that drives the host (``emulator.experiments.record``) registers
``EstimateTicks.on_tick`` as a tick observer of its rig; it lives here, in the
compiled core, because it runs on every tick of the host's motion loop (83 a
simulated second), and it needs no host code: a tick record's ``line`` and
``speeds_mm_s`` and the estimate mapped into the world frame are plain values.
It only packs them, with the truth's pose at that instant (``samples.ESTIMATE_PACKING``);
the writer builds the records (``samples.tick_record``).
"""

from __future__ import annotations

from typing import Any, Final, cast

from emulator.clock import VirtualClock
from emulator.recording import schemas
from emulator.recording.samples import ESTIMATE_PACKING, HOST_POSE_TOPIC, HOST_TICK_TOPIC
from emulator.recording.session import EmulatorRecording
from emulator.world.truth import WorldTruth

__all__ = ["HOST_POSE_TOPIC", "HOST_TICK_TOPIC", "EstimateTicks"]

_pack: Final = ESTIMATE_PACKING.pack


class EstimateTicks:
    """Feeds ``session`` the host's estimate and the truth's pose, per tick."""

    def __init__(self, session: EmulatorRecording) -> None:
        self.session = session
        self.feed = session.feed
        self.clock: VirtualClock = session.emu.clock
        self.truth: WorldTruth = session.emu.truth
        self.feed.foxglove_channel(HOST_POSE_TOPIC, "PoseInFrame")
        self.feed.json_channel(HOST_TICK_TOPIC, schemas.ESTIMATE)
        self.ticks = 0

    def on_tick(self, tr: Any, world: tuple[float, float, float]) -> None:
        """A rig tick observer: ``tr`` the host's TickRecord, ``world`` its estimate (m, rad)."""
        t = self.clock.now_ns()
        self.session.sync(t)
        x, y, h = world
        tx, ty, th = self.truth.pose
        # typed: unpacking a typed tuple costs less than indexing an object four times
        s0, s1, s2, s3 = cast(tuple[int, int, int, int], tr.speeds_mm_s)  # the host's ints
        self.feed.estimate(t, _pack(tr.line, x, y, h, tx, ty, th, s0, s1, s2, s3))
        self.ticks += 1
