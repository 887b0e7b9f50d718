"""What a recording's producers log, handed to its writer.

The producers (the bus's wire log, the truth sampler, the fault log, the host
layer) run in the robot's process, on the run's own path. With the writer in
this process (the default, ``writer.InlineSink``) the feed calls the writer's
methods at once: nothing is held, nothing is copied. With the writer in a worker
process (``emulator.recording.worker``) the feed collects plain entries
(``emulator.recording.entries``) and sends them in batches. Either way the writer gets
the entries in the order they were fed; in a batch, the truth's and the estimate's
samples and the bus messages follow the other entries, each in its own order (their
topics are their own, so every topic stays in time order).
"""

from __future__ import annotations

from typing import Any, Final, Protocol

from emulator.recording.entries import (
    CAPTURE_CLOSE,
    CAPTURE_OPEN,
    ESTIMATE,
    FOXGLOVE_CHANNEL,
    FRAMES,
    FRAMES_CONFIG,
    JSON,
    JSON_CHANNEL,
    LOG_LINE,
    POSE,
    TRANSFORMS,
    TRUTH,
    Transform,
)
from emulator.recording.writer import InlineSink, Writer
from emulator.wire import WireLog

__all__ = ["FLUSH_EVERY", "FOXGLOVE_CHANNEL", "FRAMES", "FRAMES_CONFIG", "Feed", "JSON",
           "JSON_CHANNEL", "LOG_LINE", "POSE", "Sink", "TRANSFORMS", "Transform"]

# entries (bus messages included) held before they go to a worker in one batch; with a
# live server the truth sampler flushes 25 times a simulated second, so a live viewer
# sees everything within 40 ms
FLUSH_EVERY: Final = 2048


class Sink(Protocol):
    """Where a feed's entries go: a writer in this process or in a worker."""

    @property
    def port(self) -> int | None: ...  # the live server's port, if one was asked for

    def send(self, batch: list[Any]) -> None: ...

    def close(self) -> dict[str, int]: ...  # messages written per topic


class _Samples:
    """One producer's samples held for a worker, as two plain lists: the producers whose
    topics are their own (the truth sampler, the host's estimate) go after the entries
    in a batch, as the bus messages do, so every topic stays in time order."""

    def __init__(self, kind: int) -> None:
        self.kind = kind
        self.times: list[int] = []
        self.samples: list[bytes] = []

    def take(self) -> tuple[int, str, int, tuple[list[int], list[bytes]]]:
        """The batch's entry of the samples so far; the lists start anew."""
        out = self.kind, "", 0, (self.times, self.samples)
        self.times, self.samples = [], []
        return out


class Feed:
    """The producers' side of one recording. ``last_ns`` is the newest time fed, so
    producers that learn of something late (the fault log) can keep their topics' times
    in order."""

    def __init__(self, sink: Sink, *, flush_every: int = FLUSH_EVERY) -> None:
        import orjson  # the recording's own dependency (the record extra), checked with the SDK

        self._dumps = orjson.dumps
        self._json_options = orjson.OPT_SERIALIZE_NUMPY
        self.sink = sink
        # the writer in this process, called at once; None: batches for a worker
        self._writer: Writer | None = sink.writer if isinstance(sink, InlineSink) else None
        self.last_ns = 0
        self.counts: dict[str, int] = {}  # messages written per topic, after close()
        self._batch: list[Any] = []
        # the bus messages as plain values, appended by the bus itself (I2CBus.add_wire_log,
        # session.BusFrames); they go to the writer with the entries, after them in a batch:
        # no other producer shares the frame topics, so every topic stays in time order.
        # Not in ``last_ns``: a fault-log entry keeps its own time (session.sync)
        self.wire = WireLog()
        self._flush_every = flush_every
        self._truths = _Samples(TRUTH)
        self._estimates = _Samples(ESTIMATE)
        self._topics: set[str] = set()
        self._closed = False
        # a live viewer, to hand everything to at once (the truth sampler, each sample);
        # a sink knows its port when it opens
        self.live = sink.port is not None

    @property
    def port(self) -> int | None:
        return self.sink.port

    @property
    def flush_every(self) -> int:
        return self._flush_every

    @flush_every.setter
    def flush_every(self, n: int) -> None:
        self._flush_every = n

    def _held(self) -> int:
        """Entries, samples and bus messages held for a worker."""
        return (len(self._batch) + len(self.wire) + len(self._truths.times)
                + len(self._estimates.times))

    def _hold(self, held: _Samples, t_ns: int, sample: bytes) -> None:
        held.times.append(t_ns)
        held.samples.append(sample)
        if self._held() >= self._flush_every:
            self.flush()

    def _put(self, entry: Any) -> None:
        self._batch.append(entry)
        if self._held() >= self._flush_every:
            self.flush()

    def json_channel(self, topic: str, schema: dict[str, Any]) -> None:
        if topic not in self._topics:
            self._topics.add(topic)
            if self._writer is not None:
                self._writer.json_channel(topic, schema)
            else:
                self._put((JSON_CHANNEL, topic, 0, schema))

    def foxglove_channel(self, topic: str, message: str) -> None:
        """A channel of one of Foxglove's schemas, by its ``foxglove.messages`` class name."""
        if topic not in self._topics:
            self._topics.add(topic)
            if self._writer is not None:
                self._writer.foxglove_channel(topic, message)
            else:
                self._put((FOXGLOVE_CHANNEL, topic, 0, message))

    def frames_config(self, config: dict[str, Any]) -> None:
        if self._writer is not None:
            self._writer.frames_config(config)
        else:
            self._put((FRAMES_CONFIG, "", 0, config))

    def _at(self, t_ns: int) -> None:
        if t_ns > self.last_ns:
            self.last_ns = t_ns
        if self._writer is not None and len(self.wire):  # the bus messages since
            self._writer.frames(self.wire.take())

    def log(self, topic: str, payload: dict[str, Any], t_ns: int) -> None:
        """A message of a JSON topic. Encoded now: a dict held until the batch goes out
        survived the garbage collector's young generation, whose collections then cost more
        than the encoding; bytes are not tracked, and marshal copies them as they are."""
        data = self._dumps(payload, option=self._json_options)
        if self._writer is not None:
            self._writer.json(topic, data, t_ns)
        else:
            self._put((JSON, topic, t_ns, data))
        self._at(t_ns)

    # to a worker: float() makes a numpy scalar (a float subclass) a plain float for marshal

    def pose(self, topic: str, t_ns: int, frame: str, x_m: float, y_m: float,
             yaw_rad: float) -> None:
        if self._writer is not None:
            self._writer.pose(topic, t_ns, frame, x_m, y_m, yaw_rad)
        else:
            self._put((POSE, topic, t_ns, (frame, float(x_m), float(y_m), float(yaw_rad))))
        self._at(t_ns)

    def transforms(self, topic: str, t_ns: int, transforms: list[Transform]) -> None:
        if self._writer is not None:
            self._writer.transforms(topic, t_ns, transforms)
        else:
            self._put((TRANSFORMS, topic, t_ns, [(p, c, float(x), float(y), float(yaw))
                                                 for p, c, x, y, yaw in transforms]))
        self._at(t_ns)

    def truth(self, t_ns: int, sample: bytes) -> None:
        """What the emulator knows at ``t_ns``, packed (``samples.TRUTH_PACKING``; the
        truth topics, built by the writer)."""
        if self._writer is not None:
            self._writer.truth(t_ns, sample)
        else:
            self._hold(self._truths, t_ns, sample)
        self._at(t_ns)

    def estimate(self, t_ns: int, sample: bytes) -> None:
        """The host's estimate at one of its ticks, packed (``samples.ESTIMATE_PACKING``;
        ``/host/pose``, ``/host/tick``)."""
        if self._writer is not None:
            self._writer.estimate(t_ns, sample)
        else:
            self._hold(self._estimates, t_ns, sample)
        self._at(t_ns)

    def line(self, topic: str, t_ns: int, name: str, message: str, warning: bool) -> None:
        if self._writer is not None:
            self._writer.line(topic, t_ns, name, message, warning)
        else:
            self._put((LOG_LINE, topic, t_ns, (name, message, warning)))
        self._at(t_ns)

    def _frames_now(self) -> None:
        """The bus messages so far, to the writer or into the batch, after what was fed
        (and the samples held, which are as the bus messages: after the entries)."""
        for held in (self._truths, self._estimates):
            if held.times:
                self._batch.append(held.take())
        if len(self.wire):
            if self._writer is not None:
                self._writer.frames(self.wire.take())
            else:
                self._batch.append((FRAMES, "", 0, self.wire.take()))

    def capture_open(self, path: str) -> None:
        """The bus messages from now on go to the pcap file ``path`` too, written by the
        writer from the same records as the frames (``Writer.capture_open``)."""
        self._frames_now()
        if self._writer is not None:
            self._writer.capture_open(path)
        else:
            self._put((CAPTURE_OPEN, "", 0, path))

    def capture_close(self) -> None:
        """The capture ends after the bus messages so far (complete once the writer is)."""
        self._frames_now()
        if self._writer is not None:
            self._writer.capture_close()
        else:
            self._put((CAPTURE_CLOSE, "", 0, None))

    def flush(self) -> None:
        """Hand what was fed so far to the writer (in this process: written already)."""
        self._frames_now()
        if self._batch:
            batch, self._batch = self._batch, []
            self.sink.send(batch)

    def close(self) -> dict[str, int]:
        """Flush, then wait for the writer to finish the recording; its counts per topic."""
        if not self._closed:
            self._closed = True
            self.flush()
            self.counts = self.sink.close()
        return self.counts
