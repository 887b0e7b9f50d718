"""A recording's entries as plain data: what its producers hand a writer in a worker.

An entry is a tuple ``(kind, topic, t_ns, payload)``; the kinds are this
module's constants. A batch of entries travels to the worker as one ``marshal``
string (``encode_batch`` / ``decode_batch``): every payload is built of plain
builtins (ints, floats, strings, bytes, tuples, lists, dicts), which marshal
writes three times faster than pickle does, and the worker is the same
interpreter, so the format is the same at both ends.
"""

from __future__ import annotations

import marshal
from typing import Any, Final

# (parent frame, child frame, x m, y m, yaw rad) of one transform
Transform = tuple[str, str, float, float, float]

JSON_CHANNEL: Final = 0  # payload: the topic's JSON schema (a dict)
FOXGLOVE_CHANNEL: Final = 1  # payload: the name of a foxglove.messages class ("PoseInFrame")
JSON: Final = 2  # payload: a message's JSON (bytes), encoded when it was fed
POSE: Final = 3  # payload: (frame, x m, y m, yaw rad), a foxglove.PoseInFrame
TRANSFORMS: Final = 4  # payload: a list of Transform, a foxglove.FrameTransforms
LOG_LINE: Final = 5  # payload: (name, message, warning), a foxglove.Log
FRAMES_CONFIG: Final = 6  # payload: frames.frames_config()'s, before any transaction
FRAMES: Final = 7  # payload: an emulator.wire.WireLog.take(): (starts, marks, data)
TRUTH: Final = 8  # payload: (times ns, samples packed by samples.TRUTH_PACKING)
ESTIMATE: Final = 9  # payload: (times ns, samples packed by samples.ESTIMATE_PACKING)
CAPTURE_OPEN: Final = 10  # payload: the pcap file's path: the FRAMES after it go there too
CAPTURE_CLOSE: Final = 11  # payload: None: the pcap file is complete


# marshal's version 2: the newer ones look every object up in a table of those already
# written (to write a repeated one as a reference): 15 % more encoding, for no gain here
_VERSION: Final = 2



def encode_batch(batch: list[Any]) -> bytes:
    """A batch of entries as bytes; ``ValueError`` names an entry that is not plain data."""
    try:
        return marshal.dumps(batch, _VERSION)
    except ValueError:
        for entry in batch:
            try:
                marshal.dumps(entry, _VERSION)
            except ValueError:
                raise ValueError(f"a recording entry of kind {entry[0]!r} (topic "
                                 f"{entry[1]!r}) is not plain data: {entry[3]!r}") from None
        raise


def decode_batch(data: bytes) -> list[Any]:
    """``encode_batch``'s batch; ``ValueError`` for bytes that are not one."""
    try:
        batch = marshal.loads(data)
    except (EOFError, ValueError, TypeError) as e:
        raise ValueError(f"a recording batch that cannot be read ({len(data)} bytes): {e}") from None
    if not isinstance(batch, list):
        raise ValueError(f"a recording batch is a list of entries, not {type(batch).__name__}")
    return batch
