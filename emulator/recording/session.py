"""One Emulator recorded: bus frames, truths and the fault log into one ``Recorder``.

``sync(t_ns)`` runs before anything is logged at time ``t_ns``: it logs what
happened since (fault-log entries, and whatever the host layer adds to
``syncs``), so every topic's times stay in order and equal the emulator's.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Final

from emulator.clock import seconds_to_ns
from emulator.recording import schemas
from emulator.recording.frames import BusFrames
from emulator.recording.recorder import Recorder, messages, timestamp
from emulator.recording.truth import DEFAULT_RATE_HZ, TruthSampler

LOG_TOPIC: Final = "/log"
FAULTS_TOPIC: Final = "/faults"



def log_line(t_ns: int, name: str, message: str, warning: bool = True) -> Any:
    m = messages()
    return m.Log(timestamp=timestamp(t_ns), level=m.LogLevel.Warning if warning else m.LogLevel.Info,
                 message=message, name=name)


class EmulatorRecording:
    """Records ``emu`` into an MCAP file and/or a live Foxglove server until ``close()``."""

    def __init__(self, emu: Any, mcap_path: str | Path | None = None, *,
                 foxglove_port: int | None = None, truth_rate_hz: float = DEFAULT_RATE_HZ,
                 recorder: Recorder | None = None) -> None:
        self.emu = emu
        self.rec = recorder or Recorder(mcap_path, foxglove_port=foxglove_port)
        self.syncs: list[Callable[[int], None]] = [self._faults]
        self._fault_index = 0
        self._syncing = False
        self.rec.foxglove_channel(LOG_TOPIC, messages().Log)
        self.rec.json_channel(FAULTS_TOPIC, schemas.FAULT)
        try:
            # each module's framing (protocol version) as built, to check its frames by
            framings = {fw.address: fw.framing for fw in getattr(emu, "modules", {}).values()
                        if hasattr(fw, "framing")}
            self.frames = BusFrames(self.rec, as1540=getattr(emu, "as1540", None),
                                    before_log=self.sync, framings=framings).attach(emu.i2c)
            self.truth = TruthSampler(self.rec, emu, rate_hz=truth_rate_hz, before_log=self._sample)
        except BaseException:
            self.rec.close()
            raise
        self._closed = False

    @property
    def port(self) -> int | None:
        return self.rec.port

    def sync(self, t_ns: int) -> None:
        if self._syncing:  # a sync step logging a line
            return
        self._syncing = True
        try:
            for fn in self.syncs:
                fn(t_ns)
        finally:
            self._syncing = False

    def _sample(self, t_ns: int) -> None:
        """Before each truth sample: the frames held so far go out with it (the live view
        sees them within one sample period)."""
        self.sync(t_ns)
        self.frames.flush()

    def log(self, t_ns: int, name: str, message: str, warning: bool = True) -> None:
        """A line on ``/log`` (after ``sync``, so it stays in time order)."""
        self.sync(t_ns)
        self.rec.log(LOG_TOPIC, log_line(t_ns, name, message, warning), t_ns)

    def _faults(self, t_ns: int) -> None:
        log = self.emu.faults.log
        while self._fault_index < len(log):
            r = log[self._fault_index]
            self._fault_index += 1
            t = max(seconds_to_ns(r.time_s), self.rec.last_ns)
            detail = ", ".join(f"{k}={v}" for k, v in r.detail.items())
            self.rec.log(FAULTS_TOPIC, {"time_s": r.time_s, "kind": r.kind, "target": r.target,
                                        "detail": r.detail}, t)
            self.rec.log(LOG_TOPIC, log_line(t, "faults", f"{r.kind} {r.target}"
                                             + (f" ({detail})" if detail else ""),
                                             not r.kind.endswith(":armed")), t)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.sync(self.emu.clock.now_ns())
        self.truth.close()
        self.frames.close()
        self.rec.close()

    def __enter__(self) -> EmulatorRecording:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
