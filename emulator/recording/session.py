"""One Emulator recorded: bus frames, truths and the fault log, through one ``Feed``.

``BusFrames`` hands the host bus's messages to the feed.

``sync(t_ns)`` runs before anything else is logged at time ``t_ns``: it logs what
happened since (fault-log entries, and what the host layer's ``syncs`` log once
``sync_soon()`` said they have something), so every topic's times stay in order and
equal the emulator's. A fault-log entry keeps its own time (or the newest logged,
if later), so it is logged at the next sync whenever that comes; a sync step's
entries take the sync's time, so ``sync_soon()`` also makes the next bus
transaction sync, as the first of its messages ends.

The feed's writer runs in a worker process (``emulator.recording.worker``) when
this process may use two CPUs or more, else in this process; ``worker=`` or the
environment's ``ROBOT_FIL_RECORD_WORKER`` (1 or 0) decide otherwise
(``default_worker``; docs/recordings.md says what each costs).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Final

import protocol
from emulator.bus import I2CBus
from emulator.chips.as1540 import AS1540
from emulator.clock import seconds_to_ns
from emulator.recording import schemas
from emulator.recording.feed import Feed, Sink
from emulator.recording.frames import frames_config
from emulator.recording.recorder import Recorder, RecordingUnavailable
from emulator.recording.topics import FAULTS_TOPIC, LOG_TOPIC, TRUTH_TOPICS, frame_topics, wanted
from emulator.recording.truth import DEFAULT_RATE_HZ, TruthSampler

__all__ = ["FAULTS_TOPIC", "LOG_TOPIC", "WORKER_ENV", "BusFrames", "EmulatorRecording",
           "SharedCapture", "default_worker", "open_sink"]

WORKER_ENV: Final = "ROBOT_FIL_RECORD_WORKER"


def default_worker(environ: Mapping[str, str] | None = None) -> bool:
    """Whether a recording writes in a worker process when not told: as
    ``ROBOT_FIL_RECORD_WORKER`` says (``1`` or ``0``), else when this process may run on
    two CPUs or more, so the writer has a core of its own (docs/recordings.md)."""
    env = os.environ if environ is None else environ
    value = env.get(WORKER_ENV, "").strip()
    if value:
        if value not in ("0", "1"):
            raise RecordingUnavailable(f"{WORKER_ENV} must be 0 (write in this process) or 1 "
                                       f"(in a worker process), not {value!r}")
        return value == "1"
    return len(os.sched_getaffinity(0)) >= 2 if hasattr(os, "sched_getaffinity") else (
        (os.cpu_count() or 1) >= 2)


def open_sink(mcap_path: str | Path | None, foxglove_port: int | None, *,
              worker: bool | None = None, recorder: Recorder | None = None,
              topics: frozenset[str] | None = None) -> Sink:
    """The writer of a recording: this process, or a worker (``worker``; None:
    ``default_worker()``); ``topics``: the topics it keeps (None: all)."""
    from emulator.recording.writer import InlineSink

    if recorder is not None:
        return InlineSink(recorder)
    if worker is None:
        worker = default_worker()
    if not worker:
        return InlineSink(Recorder(mcap_path, foxglove_port=foxglove_port, topics=topics))
    from emulator.recording.worker import WorkerSink

    return WorkerSink(mcap_path, foxglove_port=foxglove_port, topics=topics)


class BusFrames:
    """Feeds the host bus's messages to ``feed``; ``before_log(t_ns)`` runs before a
    transaction is kept when the feed's wire log is due or full (the host's counters
    change between transactions, never inside one).

    The feed's wire log (``emulator.wire.WireLog``) is on the bus: the bus appends each
    message to it as three plain values, as the message ends and after every tap (faults
    included), and keeps its fast path, as for a bus observer, without a record object
    per message. The messages are decoded in the writer
    (``emulator.recording.frames.FrameDecoder``)."""

    def __init__(self, feed: Feed, *, as1540: AS1540 | None = None,
                 before_log: Callable[[int], None] | None = None,
                 framings: Mapping[int, protocol.Framing] | None = None) -> None:
        """``framings``: each module's framing by address (version 1 where not given)."""
        self.feed = feed
        self.before_log = before_log
        self._bus: I2CBus | None = None
        feed.frames_config(frames_config(framings, as1540))

    def attach(self, bus: I2CBus) -> BusFrames:
        attach_wire(self.feed, bus, self.before_log)
        self._bus = bus
        return self

    def close(self) -> None:
        if self._bus is not None:
            detach_wire(self.feed, self._bus)
            self._bus = None


def attach_wire(feed: Feed, bus: I2CBus, before: Callable[[int], None] | None) -> None:
    """The feed's wire log on ``bus`` (once: the frames and a capture share it); ``before``
    runs when it is due or holds a batch's worth of messages."""
    feed.wire.before = before
    feed.wire.limit = feed.flush_every
    if feed.wire not in bus.wire_logs:
        bus.add_wire_log(feed.wire)


def detach_wire(feed: Feed, bus: I2CBus) -> None:
    if feed.wire in bus.wire_logs:
        bus.remove_wire_log(feed.wire)


class SharedCapture:
    """``--capture`` beside a recording: the pcap is written by the recording's writer
    from the recording's own log of the bus (``EmulatorRecording.capture``). ``close()``
    ends it after the messages so far; the file is complete once the recording is
    closed (its writer has written everything it was fed)."""

    def __init__(self, session: EmulatorRecording, path: Path) -> None:
        self.session = session
        self.path = path
        self._open = True

    def close(self) -> None:
        if self._open:
            self._open = False
            self.session.feed.capture_close()
            self.session.capture_closed()


class EmulatorRecording:
    """Records ``emu`` into an MCAP file and/or a live Foxglove server until ``close()``."""

    def __init__(self, emu: Any, mcap_path: str | Path | None = None, *,
                 foxglove_port: int | None = None, truth_rate_hz: float = DEFAULT_RATE_HZ,
                 recorder: Recorder | None = None, worker: bool | None = None,
                 topics: frozenset[str] | None = None) -> None:
        """``recorder``: write into this one, in this process; ``worker``: write in a
        worker process or not (None: ``default_worker()``); ``topics``: the topics the
        file keeps (None: all; ``emulator.recording.topics``): a producer whose topics
        are all left out is not attached."""
        self.emu = emu
        self.topics = topics
        # what else to log at a sync after ``sync_soon()``, after the fault log (the host
        # layer's link events)
        self.syncs: list[Callable[[int], None]] = []
        self._steps_due = False
        self._fault_log: list[Any] = emu.faults.log  # appended to, never replaced
        self._fault_index = 0
        self._syncing = False
        self.feed = Feed(open_sink(mcap_path, foxglove_port, worker=worker, recorder=recorder,
                                   topics=topics))
        self.frames: BusFrames | None = None
        self.truth: TruthSampler | None = None
        self._captures = 0  # captures open on the feed's wire log
        try:
            self.feed.foxglove_channel(LOG_TOPIC, "Log")
            self.feed.json_channel(FAULTS_TOPIC, schemas.FAULT)
            if wanted(topics, frame_topics()):
                # each module's framing (protocol version) as built, to check its frames by
                framings = {fw.address: fw.framing for fw in getattr(emu, "modules", {}).values()
                            if hasattr(fw, "framing")}
                self.frames = BusFrames(self.feed, as1540=getattr(emu, "as1540", None),
                                        before_log=self.sync, framings=framings).attach(emu.i2c)
            if wanted(topics, TRUTH_TOPICS):
                self.truth = TruthSampler(self.feed, emu, rate_hz=truth_rate_hz,
                                          before_log=self.sync)
            self.feed.flush()  # the channels: a live viewer sees them before the robot runs
        except BaseException:
            self.feed.close()
            raise
        self._closed = False

    @property
    def port(self) -> int | None:
        return self.feed.port

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic, once closed."""
        return self.feed.counts

    def sync(self, t_ns: int) -> None:
        if self._syncing:  # a sync step logging a line
            return
        self._syncing = True
        try:
            if self._fault_index < len(self._fault_log):
                self._faults(t_ns)
            if self._steps_due:
                self._steps_due = False
                for fn in self.syncs:
                    fn(t_ns)
            if len(self.feed.wire) >= self.feed.flush_every:
                # the bus messages are bounded by the batch, also when nothing else is fed
                self.feed.flush()
        finally:
            self._syncing = False

    def sync_soon(self) -> None:
        """The ``syncs`` have something to log (the host's link counters grew): they run at
        the next sync, which the next bus transaction makes (its first message's end)."""
        self._steps_due = True
        self.feed.wire.due = True

    def capture(self, path: str | Path) -> SharedCapture:
        """``--capture path`` of this emulator's bus, written by this recording's writer
        from its own log of the bus (from the messages after this call on)."""
        from emulator.capture import PcapWriter

        PcapWriter(path).close()  # a path that cannot be written is an error now, not later
        attach_wire(self.feed, self.emu.i2c, self.sync)
        self._captures += 1
        self.feed.capture_open(str(path))
        return SharedCapture(self, Path(path))

    def capture_closed(self) -> None:
        self._captures -= 1
        if self._captures == 0 and self.frames is None:
            detach_wire(self.feed, self.emu.i2c)

    def log(self, t_ns: int, name: str, message: str, warning: bool = True) -> None:
        """A line on ``/log`` (after ``sync``, so it stays in time order)."""
        self.sync(t_ns)
        self.feed.line(LOG_TOPIC, t_ns, name, message, warning)

    def _faults(self, t_ns: int) -> None:
        log = self._fault_log
        while self._fault_index < len(log):
            r = log[self._fault_index]
            self._fault_index += 1
            t = max(seconds_to_ns(r.time_s), self.feed.last_ns)
            detail = ", ".join(f"{k}={v}" for k, v in r.detail.items())
            self.feed.log(FAULTS_TOPIC, {"time_s": r.time_s, "kind": r.kind, "target": r.target,
                                         "detail": dict(r.detail)}, t)
            self.feed.line(LOG_TOPIC, t, "faults", f"{r.kind} {r.target}"
                           + (f" ({detail})" if detail else ""), not r.kind.endswith(":armed"))

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.sync(self.emu.clock.now_ns())
        if self.truth is not None:
            self.truth.close()
        if self.frames is not None:
            self.frames.close()
        detach_wire(self.feed, self.emu.i2c)
        self.feed.close()

    def __enter__(self) -> EmulatorRecording:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
