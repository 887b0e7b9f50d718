"""The feed: what the robot's process hands the recording's writer, and how it is packed."""

from __future__ import annotations

import marshal

import pytest

from emulator.bus import MessageRecord, as_message_record
from emulator.recording import entries as kinds
from emulator.recording.entries import decode_batch, encode_batch
from emulator.recording.feed import Feed
from emulator.recording.samples import ESTIMATE_PACKING, TRUTH_PACKING
from emulator.wire import WireLog, decode

# bus messages as a bus's wire log decodes them (emulator.wire.WireRecord)
RECORDS = [
    (0, 400_000, 0x10, False, b"\x21\x21", True, False),
    (500_000, 3_100_000, 0x10, True, bytes(range(32)), True, True),
    (2**40, 2**40 + 90_000, 0x48, False, b"", False, False),  # a NACKed probe
    (7, 8, 0x7F, True, b"\xff", False, True),
]


def _log(wire, records):
    """``records`` into ``wire``, as the bus writes them."""
    for i, (start, end, addr, read, data, acked, rep) in enumerate(records):
        wire.message(i == 0, start, end, addr, read, data, acked, rep)


def _wire(records):
    """The FRAMES payload of ``records`` (a wire log's ``take()``)."""
    log = WireLog()
    _log(log, records)
    return log.take()

# one of each kind of entry, as the producers make them
BATCH = [
    (kinds.JSON_CHANNEL, "/a", 0, {"type": "object", "properties": {"x": {"type": "number"}}}),
    (kinds.FOXGLOVE_CHANNEL, "/p", 0, "PoseInFrame"),
    (kinds.FRAMES_CONFIG, "", 0, {"versions": {0x10: 2}, "as1540": (0x48, 2.5)}),
    (kinds.JSON, "/a", 5, b'{"x":1.5}'),
    (kinds.POSE, "/p", 6, ("world", 0.5, -1.25, 3.0)),
    (kinds.TRANSFORMS, "/tf", 7, [("world", "robot", 0.5, -1.25, 3.0)]),
    (kinds.LOG_LINE, "/log", 8, ("faults", "corrupt motor", True)),
    (kinds.FRAMES, "", 0, _wire(RECORDS)),
    (kinds.TRUTH, "", 0, ([9], [TRUTH_PACKING.pack(
        0.5, -1.25, 3.0, 0.2, 0.0, -0.1, *(101.0, 99.5, 0.4, 0.25, 1, 31.5, False) * 4,
        11.9, 12.1, 0.93, 1.7, 11.8, 11.9, False, 0, 5)])),
    (kinds.ESTIMATE, "", 0, ([10, 11], [ESTIMATE_PACKING.pack(
        3, 0.5, -1.2, 3.1, 0.5, -1.25, 3.0, 100, 100, 100, 100)] * 2)),
]


def _roundtrip(batch: list) -> list:
    return decode_batch(encode_batch(batch))


@pytest.mark.parametrize("entry", BATCH, ids=lambda e: str(e[0]))
def test_an_entry_reaches_the_worker_as_it_was_fed(entry):
    assert _roundtrip([entry]) == [entry]


def test_a_batch_keeps_its_entries_and_bus_messages_in_order():
    out = _roundtrip(BATCH)
    assert out == BATCH
    (frames,) = [e for e in out if e[0] == kinds.FRAMES]
    assert decode(frames[3]) == RECORDS


def test_an_entry_that_is_not_plain_data_is_named():
    class Reading:
        pass

    with pytest.raises(ValueError, match=r"kind 2 \(topic '/a'\) is not plain data"):
        encode_batch([BATCH[3], (kinds.JSON, "/a", 9, Reading())])


@pytest.mark.parametrize("data", [b"", b"\x00\x01", encode_batch(BATCH)[:-3],
                                  marshal.dumps(BATCH[0])], ids=["empty", "garbage", "cut", "not a list"])
def test_bytes_that_are_no_batch_are_an_error(data):
    with pytest.raises(ValueError, match="recording batch"):
        decode_batch(data)


class _Keep:
    """A sink that keeps the batches."""

    port = None

    def __init__(self):
        self.batches = []

    def send(self, batch):
        self.batches.append(batch)

    def close(self):
        return {"/a": 1}


def test_a_bus_builds_the_same_records_as_the_named_tuple():
    for w in RECORDS:
        built = as_message_record(w)
        assert built == MessageRecord(*w) and type(built) is MessageRecord and built.data == w[4]


def test_a_feed_knows_a_live_viewer_from_its_sink():
    live = _Keep()
    live.port = 8765
    assert Feed(live).live and not Feed(_Keep()).live


def test_a_batch_holds_the_entries_in_order_then_the_samples_and_the_bus_messages():
    """Samples and bus messages go after the entries: their topics are their own."""
    sink = _Keep()
    feed = Feed(sink)
    feed.json_channel("/a", {"type": "object"})
    feed.json_channel("/a", {"type": "object"})  # declared once
    _log(feed.wire, RECORDS[:2])  # as the bus writes them
    feed.estimate(45, b"e1")
    feed.log("/a", {"x": 1}, 50)
    feed.truth(55, b"t1")
    feed.line("/log", 40, "faults", "corrupt", True)
    feed.estimate(60, b"e2")
    assert feed.last_ns == 60  # the newest time of the entries and samples, not of the bus
    feed.flush()
    (batch,) = sink.batches
    assert [e[0] for e in batch] == [kinds.JSON_CHANNEL, kinds.JSON, kinds.LOG_LINE,
                                     kinds.TRUTH, kinds.ESTIMATE, kinds.FRAMES]
    assert batch[3][3] == ([55], [b"t1"]) and batch[4][3] == ([45, 60], [b"e1", b"e2"])
    assert decode(batch[-1][3]) == RECORDS[:2]
    assert feed.close() == {"/a": 1} and feed.close() == {"/a": 1}
    assert len(sink.batches) == 1  # nothing more to send


def test_a_full_batch_goes_out_by_itself():
    sink = _Keep()
    feed = Feed(sink, flush_every=2)
    feed.log("/a", {}, 1)
    assert not sink.batches
    feed.log("/a", {}, 2)
    assert len(sink.batches) == 1
    _log(feed.wire, RECORDS[1:2])  # bus messages count as entries
    assert len(sink.batches) == 1  # checked when an entry is fed
    feed.log("/a", {}, 3)
    assert len(sink.batches) == 2 and sink.batches[1] == [
        (kinds.JSON, "/a", 3, b"{}"), (kinds.FRAMES, "", 0, _wire(RECORDS[1:2]))]
    assert len(feed.wire) == 0


def test_numpy_values_go_to_a_worker_as_plain_floats():
    import numpy as np

    sink = _Keep()
    feed = Feed(sink)
    feed.pose("/p", 1, "world", np.float64(0.5), 1.0, np.float64(2.0))
    feed.transforms("/tf", 2, [("world", "robot", np.float64(0.5), 0.0, np.float64(1.0))])
    feed.flush()
    assert _roundtrip(sink.batches[0]) == sink.batches[0]


def test_a_feed_in_this_process_writes_each_entry_at_once(tmp_path):
    """With the writer in this process nothing waits for a batch: a message is in the
    recording as soon as it was fed."""
    from emulator.recording.recorder import Recorder
    from emulator.recording.writer import InlineSink

    rec = Recorder(tmp_path / "a.mcap")
    feed = Feed(InlineSink(rec))
    feed.json_channel("/a", {"type": "object"})
    feed.foxglove_channel("/p", "PoseInFrame")
    feed.log("/a", {"x": 1}, 50)
    feed.pose("/p", 60, "world", 1.0, 2.0, 0.5)
    assert rec.counts == {"/a": 1, "/p": 1} and feed.last_ns == 60
    assert feed.close() == {"/a": 1, "/p": 1}


def test_a_feed_in_this_process_writes_the_bus_messages_with_the_next_entry(tmp_path):
    from emulator.recording.frames import FRAMES_TOPIC, frames_config
    from emulator.recording.recorder import Recorder
    from emulator.recording.writer import InlineSink

    rec = Recorder(tmp_path / "a.mcap")
    feed = Feed(InlineSink(rec))
    feed.frames_config(frames_config())
    feed.json_channel("/a", {"type": "object"})
    _log(feed.wire, RECORDS[:2])  # as the bus writes them
    assert FRAMES_TOPIC not in rec.counts or rec.counts[FRAMES_TOPIC] == 0
    feed.log("/a", {}, 9_000_000)
    assert rec.counts[FRAMES_TOPIC] == 2 and len(feed.wire) == 0
    _log(feed.wire, RECORDS[2:3])
    assert feed.close()[FRAMES_TOPIC] == 3  # the rest at the end
