"""Reading recordings back the way a user's tools do: the mcap reader library, a WebSocket client."""

from __future__ import annotations

import json
import struct
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.reader import make_reader

FOXGLOVE_SUBPROTOCOL = "foxglove.sdk.v1"


@dataclass
class Recording:
    schemas: dict[str, str] = field(default_factory=dict)  # topic -> schema name
    encodings: dict[str, str] = field(default_factory=dict)  # topic -> message encoding
    times: dict[str, list[int]] = field(default_factory=lambda: defaultdict(list))
    json: dict[str, list[Any]] = field(default_factory=lambda: defaultdict(list))
    counts: dict[str, int] = field(default_factory=dict)  # from the summary's statistics
    order: list[int] = field(default_factory=list)  # every log time in file order


def read_recording(path: Path) -> Recording:
    out = Recording()
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        for cid, n in summary.statistics.channel_message_counts.items():
            out.counts[summary.channels[cid].topic] = n
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            topic = channel.topic
            out.schemas[topic] = schema.name if schema is not None else ""
            out.encodings[topic] = channel.message_encoding
            out.times[topic].append(message.log_time)
            out.order.append(message.log_time)
            if channel.message_encoding == "json":
                out.json[topic].append(json.loads(message.data))
    return out


def receive_topic(port: int, topic: str, n: int, *, drive: Any = None) -> list[tuple[int, bytes]]:
    """Subscribe to ``topic`` on a live Foxglove server and return ``n`` (log time, payload).

    ``drive()`` is called between receives (to run a robot in the same thread). Waits for
    the messages however long they take: the calling test's pytest-timeout stops a hang."""
    from websockets.sync.client import connect

    with connect(f"ws://127.0.0.1:{port}", subprotocols=[FOXGLOVE_SUBPROTOCOL],
                 open_timeout=None) as ws:
        assert ws.subprotocol == FOXGLOVE_SUBPROTOCOL
        channel = None
        while channel is None:  # until the server advertises the topic
            msg = ws.recv()
            if isinstance(msg, str):
                op = json.loads(msg)
                if op.get("op") == "advertise":
                    channel = next((c for c in op["channels"] if c["topic"] == topic), None)
        ws.send(json.dumps({"op": "subscribe",
                            "subscriptions": [{"id": 1, "channelId": channel["id"]}]}))
        got: list[tuple[int, bytes]] = []
        while len(got) < n:
            if drive is not None:
                drive()
                try:  # what that drive sent, or the next drive when nothing came yet
                    msg = ws.recv(timeout=0.2)
                except TimeoutError:
                    continue
            else:
                msg = ws.recv()
            if isinstance(msg, bytes) and msg[0] == 0x01:  # MessageData
                _op, sub, log_time = struct.unpack_from("<BIQ", msg)
                assert sub == 1
                got.append((log_time, msg[13:]))
    return got
