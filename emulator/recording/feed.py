"""What a recording's producers log, as plain data, batched for its writer.

The producers (the bus observer, the truth sampler, the fault log, the host
layer) run in the robot's process, on the run's own path; building the
Foxglove messages, decoding the bus and writing (foxglove-sdk, protobuf, zstd)
happen in the writer, ``emulator.recording.writer``, in batches: in the same
process, or in a worker process (``emulator.recording.worker``) when asked. The
writer applies the entries in the order they were fed.

An entry is a tuple ``(kind, topic, t_ns, payload)``; the kinds are this
module's constants. The bus messages, hundreds a simulated second, are packed
into one byte string per batch instead (``pack_wire``/``unpack_wire``): a
tuple per message cost more to pickle than all the other entries together.
"""

from __future__ import annotations

import struct
from typing import Any, Final, Protocol

from emulator.bus import MessageRecord

# an I2C message as it was on the wire: emulator.bus.MessageRecord's fields, as a tuple
# (start_ns, end_ns, addr, read, data, acked, repeated_start)
WireRecord = tuple[int, int, int, bool, bytes, bool, bool]
# a packed message: start_ns, end_ns, address, flags, length of the data; then the data
_WIRE_HEAD: Final = struct.Struct("<qqBBH")
_READ: Final = 1
_ACKED: Final = 2
_REPEATED_START: Final = 4
# (parent frame, child frame, x m, y m, yaw rad) of one transform
Transform = tuple[str, str, float, float, float]

JSON_CHANNEL: Final = 0  # payload: the topic's JSON schema (a dict)
FOXGLOVE_CHANNEL: Final = 1  # payload: the name of a foxglove.messages class ("PoseInFrame")
JSON: Final = 2  # payload: a message's JSON (bytes), encoded when it was fed
POSE: Final = 3  # payload: (frame, x m, y m, yaw rad), a foxglove.PoseInFrame
TRANSFORMS: Final = 4  # payload: a list of Transform, a foxglove.FrameTransforms
LOG_LINE: Final = 5  # payload: (name, message, warning), a foxglove.Log
FRAMES_CONFIG: Final = 6  # payload: frames.frames_config()'s, before any transaction
FRAMES: Final = 7  # payload: bus messages packed by pack_wire, in bus order

# entries held before they go to the writer in one batch (bus messages count by their
# bytes: ~40 each); with a live server the truth sampler flushes 25 times a simulated
# second, so a live viewer sees everything within 40 ms
FLUSH_EVERY: Final = 2048
_WIRE_BYTES_PER_ENTRY: Final = 40


def pack_wire(out: bytearray, r: MessageRecord) -> None:
    data = r.data
    flags = (_READ if r.read else 0) | (_ACKED if r.acked else 0) | (
        _REPEATED_START if r.repeated_start else 0)
    out += _WIRE_HEAD.pack(r.start_ns, r.end_ns, r.addr, flags, len(data))
    out += data


def unpack_wire(packed: bytes) -> list[WireRecord]:
    out: list[WireRecord] = []
    at, end, head = 0, len(packed), _WIRE_HEAD.size
    while at < end:
        start_ns, end_ns, addr, flags, n = _WIRE_HEAD.unpack_from(packed, at)
        at += head
        out.append((start_ns, end_ns, addr, bool(flags & _READ), packed[at:at + n],
                    bool(flags & _ACKED), bool(flags & _REPEATED_START)))
        at += n
    if at != end:
        raise ValueError(f"bus messages packed wrongly: {at - end} bytes past the end")
    return out


class Sink(Protocol):
    """Where a feed's batches go: a writer in this process or in a worker."""

    @property
    def port(self) -> int | None: ...  # the live server's port, if one was asked for

    def send(self, batch: list[Any]) -> None: ...

    def close(self) -> dict[str, int]: ...  # messages written per topic


class Feed:
    """The producers' side of one recording. ``last_ns`` is the newest time fed, so
    producers that learn of something late (the fault log) can keep their topics' times
    in order."""

    def __init__(self, sink: Sink, *, flush_every: int = FLUSH_EVERY) -> None:
        import orjson  # the recording's own dependency (the record extra), checked with the SDK

        self._dumps = orjson.dumps
        self._json_options = orjson.OPT_SERIALIZE_NUMPY
        self.sink = sink
        self.last_ns = 0
        self.counts: dict[str, int] = {}  # messages written per topic, after close()
        self._batch: list[Any] = []
        self._wire = bytearray()  # the batch's bus messages, packed
        self._flush_every = flush_every
        self._wire_max = flush_every * _WIRE_BYTES_PER_ENTRY
        self._topics: set[str] = set()
        self._closed = False

    @property
    def port(self) -> int | None:
        return self.sink.port

    @property
    def flush_every(self) -> int:
        return self._flush_every

    @flush_every.setter
    def flush_every(self, n: int) -> None:
        self._flush_every = n
        self._wire_max = n * _WIRE_BYTES_PER_ENTRY

    def _put(self, entry: Any) -> None:
        batch = self._batch
        batch.append(entry)
        if len(batch) >= self._flush_every:
            self.flush()

    def json_channel(self, topic: str, schema: dict[str, Any]) -> None:
        if topic not in self._topics:
            self._topics.add(topic)
            self._put((JSON_CHANNEL, topic, 0, schema))

    def foxglove_channel(self, topic: str, message: str) -> None:
        """A channel of one of Foxglove's schemas, by its ``foxglove.messages`` class name."""
        if topic not in self._topics:
            self._topics.add(topic)
            self._put((FOXGLOVE_CHANNEL, topic, 0, message))

    def frames_config(self, config: dict[str, Any]) -> None:
        self._put((FRAMES_CONFIG, "", 0, config))

    def _at(self, t_ns: int) -> None:
        if t_ns > self.last_ns:
            self.last_ns = t_ns

    def log(self, topic: str, payload: dict[str, Any], t_ns: int) -> None:
        """A message of a JSON topic. Encoded now: a dict held until the batch goes out
        survived the garbage collector's young generation, whose collections then cost more
        than the encoding; bytes are not tracked, and pickle copies them as they are."""
        self._put((JSON, topic, t_ns, self._dumps(payload, option=self._json_options)))
        self._at(t_ns)

    def pose(self, topic: str, t_ns: int, frame: str, x_m: float, y_m: float,
             yaw_rad: float) -> None:
        self._put((POSE, topic, t_ns, (frame, x_m, y_m, yaw_rad)))
        self._at(t_ns)

    def transforms(self, topic: str, t_ns: int, transforms: list[Transform]) -> None:
        self._put((TRANSFORMS, topic, t_ns, transforms))
        self._at(t_ns)

    def line(self, topic: str, t_ns: int, name: str, message: str, warning: bool) -> None:
        self._put((LOG_LINE, topic, t_ns, (name, message, warning)))
        self._at(t_ns)

    def transaction(self, records: list[MessageRecord]) -> None:
        """One bus transaction's messages, decoded by the writer into the frame topics.

        They go after the batch's other entries: no other producer shares the frame
        topics, and every topic stays in time order. Not in ``last_ns``: the fault log
        is synced before each transaction, so its entries keep their own times."""
        wire = self._wire
        for r in records:
            pack_wire(wire, r)
        if len(wire) >= self._wire_max:
            self.flush()

    def flush(self) -> None:
        """Hand what was fed so far to the writer."""
        if self._wire:
            self._batch.append((FRAMES, "", 0, bytes(self._wire)))
            self._wire = bytearray()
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
