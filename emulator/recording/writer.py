"""The writer's side of a recording: a feed's entries encoded and logged to a ``Recorder``.

It runs wherever the recording's sinks are: in the robot's own process
(``InlineSink``, the default) or in a worker process (``emulator.recording.worker``). Either way the same ``Writer.apply`` turns the entries into
foxglove messages, JSON and decoded bus frames, so a recording is the same
wherever it was written.
"""

from __future__ import annotations

import math
from typing import Any

from emulator.recording import feed as kinds
from emulator.recording.feed import Transform
from emulator.recording.frames import FrameDecoder
from emulator.recording.recorder import Recorder, messages, timestamp


def quaternion_z(yaw_rad: float) -> Any:
    half = yaw_rad / 2.0
    return messages().Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half))


def pose_msg(t_ns: int, frame: str, x_m: float, y_m: float, yaw_rad: float) -> Any:
    m = messages()
    return m.PoseInFrame(timestamp=timestamp(t_ns), frame_id=frame,
                         pose=m.Pose(position=m.Vector3(x=x_m, y=y_m, z=0.0),
                                     orientation=quaternion_z(yaw_rad)))


def transform_msg(t_ns: int, tf: Transform) -> Any:
    parent, child, x_m, y_m, yaw_rad = tf
    m = messages()
    return m.FrameTransform(timestamp=timestamp(t_ns), parent_frame_id=parent, child_frame_id=child,
                            translation=m.Vector3(x=x_m, y=y_m, z=0.0), rotation=quaternion_z(yaw_rad))


def log_msg(t_ns: int, name: str, message: str, warning: bool) -> Any:
    m = messages()
    return m.Log(timestamp=timestamp(t_ns), level=m.LogLevel.Warning if warning else m.LogLevel.Info,
                 message=message, name=name)


class Writer:
    """Applies a feed's batches, in order, to ``rec``."""

    def __init__(self, rec: Recorder) -> None:
        self.rec = rec
        self.frames: FrameDecoder | None = None

    def apply(self, batch: list[Any]) -> None:
        rec = self.rec
        for entry in batch:
            kind, topic, t, payload = entry
            if kind == kinds.FRAMES:
                if self.frames is None:
                    raise ValueError("bus messages fed before the frames' configuration")
                self.frames.decode(kinds.unpack_wire(payload))
            elif kind == kinds.JSON:
                rec.log_bytes(topic, payload, t)
            elif kind == kinds.POSE:
                frame, x, y, yaw = payload
                rec.log(topic, pose_msg(t, frame, x, y, yaw), t)
            elif kind == kinds.TRANSFORMS:
                rec.log(topic, messages().FrameTransforms(
                    transforms=[transform_msg(t, tf) for tf in payload]), t)
            elif kind == kinds.LOG_LINE:
                name, message, warning = payload
                rec.log(topic, log_msg(t, name, message, warning), t)
            elif kind == kinds.JSON_CHANNEL:
                rec.json_channel(topic, payload)
            elif kind == kinds.FOXGLOVE_CHANNEL:
                rec.foxglove_channel(topic, getattr(messages(), payload))
            elif kind == kinds.FRAMES_CONFIG:
                self.frames = FrameDecoder(rec, payload)
            else:
                raise ValueError(f"unknown recording entry kind {kind!r} (topic {topic!r})")

    def close(self) -> dict[str, int]:
        """Closes the sinks; the messages written per topic."""
        self.rec.close()
        return dict(self.rec.counts)


class InlineSink:
    """A feed's sink that writes in this process (the default; docs/recordings.md)."""

    def __init__(self, rec: Recorder) -> None:
        self.writer = Writer(rec)

    @property
    def port(self) -> int | None:
        return self.writer.rec.port

    def send(self, batch: list[Any]) -> None:
        self.writer.apply(batch)

    def close(self) -> dict[str, int]:
        return self.writer.close()
