"""Recordings of a run as MCAP files and a live Foxglove view (docs/recordings.md).

``Recorder`` owns the sinks (an MCAP file, a Foxglove WebSocket server) and the
channels; ``EmulatorRecording`` fills it from one Emulator through observers
only (a wire log on the bus, a clock event, the fault log). The host's own view (its pose
estimate, its link counters) is added by ``emulator.experiments.record``, the
layer that drives the host against the emulator.
"""


from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from emulator.recording.recorder import Recorder, RecordingUnavailable
    from emulator.recording.session import EmulatorRecording

__all__ = ["EmulatorRecording", "Recorder", "RecordingUnavailable"]


def __getattr__(name: str) -> Any:
    # resolved on first use, so that the command lines that only mount ``--record`` options
    # (robot-emu --help, robot-emu run without --record) do not import the MCAP stack;
    # plain imports, which lint-imports sees
    if name in ("Recorder", "RecordingUnavailable"):
        from emulator.recording import recorder

        return getattr(recorder, name)
    if name == "EmulatorRecording":
        from emulator.recording import session

        return session.EmulatorRecording
    raise AttributeError(f"module 'emulator.recording' has no attribute {name!r}")
