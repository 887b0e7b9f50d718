"""The feed: what the robot's process hands the recording's writer, and how it is packed."""

from __future__ import annotations

import pytest

from emulator.bus import MessageRecord
from emulator.recording import feed as kinds
from emulator.recording.feed import Feed, pack_wire, unpack_wire

RECORDS = [
    MessageRecord(0, 400_000, 0x10, False, b"\x21\x21", True, False),
    MessageRecord(500_000, 3_100_000, 0x10, True, bytes(range(32)), True, True),
    MessageRecord(2**40, 2**40 + 90_000, 0x48, False, b"", False, False),  # a NACKed probe
    MessageRecord(7, 8, 0x7F, True, b"\xff", False, True),
]


def _roundtrip(records: list[MessageRecord]) -> list[MessageRecord]:
    out = bytearray()
    for r in records:
        pack_wire(out, r)
    return [MessageRecord(*t) for t in unpack_wire(bytes(out))]


@pytest.mark.parametrize("record", RECORDS)
def test_a_bus_message_packs_and_unpacks_as_it_was(record):
    assert _roundtrip([record]) == [record]


def test_messages_keep_their_order():
    assert _roundtrip(RECORDS) == RECORDS


@pytest.mark.parametrize("cut", [1, 19, 21])
def test_a_cut_stream_is_an_error(cut):
    out = bytearray()
    pack_wire(out, RECORDS[1])
    with pytest.raises(ValueError, match="packed wrongly"):
        unpack_wire(bytes(out[:-cut] if cut < 21 else out[:cut]))


class _Keep:
    """A sink that keeps the batches."""

    port = None

    def __init__(self):
        self.batches = []

    def send(self, batch):
        self.batches.append(batch)

    def close(self):
        return {"/a": 1}


def test_a_batch_holds_the_entries_in_order_then_the_bus_messages():
    sink = _Keep()
    feed = Feed(sink)
    feed.json_channel("/a", {"type": "object"})
    feed.json_channel("/a", {"type": "object"})  # declared once
    feed.transaction(RECORDS[:2])
    feed.log("/a", {"x": 1}, 50)
    feed.line("/log", 40, "faults", "corrupt", True)
    assert feed.last_ns == 50  # the newest time of the entries, not of the bus messages
    feed.flush()
    (batch,) = sink.batches
    assert [e[0] for e in batch] == [kinds.JSON_CHANNEL, kinds.JSON, kinds.LOG_LINE, kinds.FRAMES]
    assert [MessageRecord(*t) for t in unpack_wire(batch[-1][3])] == RECORDS[:2]
    assert feed.close() == {"/a": 1} and feed.close() == {"/a": 1}
    assert len(sink.batches) == 1  # nothing more to send


def test_a_full_batch_goes_out_by_itself():
    sink = _Keep()
    feed = Feed(sink, flush_every=2)
    feed.log("/a", {}, 1)
    assert not sink.batches
    feed.log("/a", {}, 2)
    assert len(sink.batches) == 1
    for _ in range(3):  # bus messages count by their bytes
        feed.transaction(RECORDS[1:2])
    assert len(sink.batches) == 2 and sink.batches[1][-1][0] == kinds.FRAMES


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
