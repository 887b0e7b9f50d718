"""The host's estimate in a recording: one pose and one ``/host/tick`` record per tick.

The layer that drives the host (``emulator.experiments.record``) registers
``EstimateTicks.on_tick`` as a tick observer of its rig; it lives here, in the
compiled core, because it runs on every tick of the host's motion loop (83 a
simulated second), and it needs no host code: a tick record's ``line`` and
``speeds_mm_s`` and the estimate mapped into the world frame are plain values.
"""

from __future__ import annotations

import math
from typing import Any, Final

from emulator.clock import VirtualClock
from emulator.recording import schemas
from emulator.recording.session import EmulatorRecording
from emulator.recording.truth import WORLD_FRAME
from emulator.world.angles import wrap_deg
from emulator.world.truth import WorldTruth

HOST_POSE_TOPIC: Final = "/host/pose"
HOST_TICK_TOPIC: Final = "/host/tick"


class EstimateTicks:
    """Feeds ``session`` the host's estimate and its error from the truth, per tick."""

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
        feed = self.feed
        feed.pose(HOST_POSE_TOPIC, t, WORLD_FRAME, x, y, h)
        feed.log(HOST_TICK_TOPIC, {
            "line": tr.line, "x_m": x, "y_m": y, "heading_deg": wrap_deg(math.degrees(h)),
            "commanded_speeds_mm_s": list(tr.speeds_mm_s),
            "error_position_m": math.hypot(x - tx, y - ty),
            "error_heading_deg": abs(wrap_deg(math.degrees(h - th))),
        }, t)
        self.ticks += 1
