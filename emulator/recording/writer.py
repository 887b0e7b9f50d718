"""The writer's side of a recording: a feed's entries encoded and logged to a ``Recorder``.

It runs wherever the recording's sinks are: in the robot's own process
(``InlineSink``, the default, where the feed calls the writer's methods as the
run goes) or in a worker process (``emulator.recording.worker``, batches through
``Writer.apply``). Either way the same methods turn the entries into foxglove
messages, JSON and decoded bus frames, so a recording is the same wherever it
was written.
"""

from __future__ import annotations

import math
from typing import Any

from emulator.capture import PcapWriter
from emulator.recording import entries as kinds
from emulator.recording import samples
from emulator.recording.entries import Transform
from emulator.recording.frames import FrameDecoder
from emulator.recording.recorder import Recorder, messages, timestamp
from emulator.wire import Logged, decode, encode


def quaternion_z(yaw_rad: float) -> Any:
    # the messages' fields default to 0.0: each keyword given costs the SDK's parsing
    half = yaw_rad / 2.0
    return messages().Quaternion(z=math.sin(half), w=math.cos(half))


def pose_msg(t_ns: int, frame: str, x_m: float, y_m: float, yaw_rad: float) -> Any:
    m = messages()
    return m.PoseInFrame(timestamp=timestamp(t_ns), frame_id=frame,
                         pose=m.Pose(position=m.Vector3(x=x_m, y=y_m),
                                     orientation=quaternion_z(yaw_rad)))


def transform_msg(t_ns: int, tf: Transform) -> Any:
    parent, child, x_m, y_m, yaw_rad = tf
    m = messages()
    return m.FrameTransform(timestamp=timestamp(t_ns), parent_frame_id=parent, child_frame_id=child,
                            translation=m.Vector3(x=x_m, y=y_m), rotation=quaternion_z(yaw_rad))


def log_msg(t_ns: int, name: str, message: str, warning: bool) -> Any:
    m = messages()
    return m.Log(timestamp=timestamp(t_ns), level=m.LogLevel.Warning if warning else m.LogLevel.Info,
                 message=message, name=name)


class Writer:
    """Writes a recording's entries to ``rec``: one method per kind of entry, called
    directly by a feed in this process, or through ``apply`` for a batch from a worker's
    pipe. Either way the same methods write, so the file is the same.

    A pcap capture of the same bus (``capture_open``) is written here too, from the
    same log of the bus as the frames (``emulator.wire``)."""

    def __init__(self, rec: Recorder) -> None:
        self.rec = rec
        self.decoder: FrameDecoder | None = None
        self.pcap: PcapWriter | None = None

    def json_channel(self, topic: str, schema: dict[str, Any]) -> None:
        self.rec.json_channel(topic, schema)

    def foxglove_channel(self, topic: str, message: str) -> None:
        self.rec.foxglove_channel(topic, getattr(messages(), message))

    def frames_config(self, config: dict[str, Any]) -> None:
        self.decoder = FrameDecoder(self.rec, config)

    def json(self, topic: str, data: bytes, t_ns: int) -> None:
        self.rec.log_bytes(topic, data, t_ns)

    def pose(self, topic: str, t_ns: int, frame: str, x_m: float, y_m: float,
             yaw_rad: float) -> None:
        self.rec.log(topic, pose_msg(t_ns, frame, x_m, y_m, yaw_rad), t_ns)

    def transforms(self, topic: str, t_ns: int, transforms: list[Transform]) -> None:
        self.rec.log(topic, messages().FrameTransforms(
            transforms=[transform_msg(t_ns, tf) for tf in transforms]), t_ns)

    def line(self, topic: str, t_ns: int, name: str, message: str, warning: bool) -> None:
        self.rec.log(topic, log_msg(t_ns, name, message, warning), t_ns)

    def truth(self, t_ns: int, packed: bytes) -> None:
        """The truth topics of one sample (``samples.TRUTH_PACKING``): pose, the world ->
        robot transform, body, wheels, power."""
        pose, body, wheels, power = samples.unpack_truth(packed)
        x, y, h = pose
        rec = self.rec
        self.pose(samples.TRUTH_POSE_TOPIC, t_ns, samples.WORLD_FRAME, x, y, h)
        self.transforms(samples.TF_TOPIC, t_ns, [(samples.WORLD_FRAME, samples.ROBOT_FRAME,
                                                  x, y, h)])
        rec.log(samples.TRUTH_BODY_TOPIC, samples.body_record(pose, body), t_ns)
        rec.log(samples.WHEELS_TOPIC, samples.wheels_record(wheels), t_ns)
        rec.log(samples.POWER_TOPIC, samples.power_record(power), t_ns)

    def estimate(self, t_ns: int, packed: bytes) -> None:
        """The host's estimate at one tick (``samples.ESTIMATE_PACKING``): its pose and its
        ``/host/tick`` record."""
        sample = samples.unpack_estimate(packed)
        _line, x, y, h, _tx, _ty, _th, _speeds = sample
        self.pose(samples.HOST_POSE_TOPIC, t_ns, samples.WORLD_FRAME, x, y, h)
        self.rec.log(samples.HOST_TICK_TOPIC, samples.tick_record(sample), t_ns)

    def capture_open(self, path: str) -> None:
        """The bus messages from now on go to the pcap file ``path`` too."""
        self.capture_close()
        self.pcap = PcapWriter(path)

    def capture_close(self) -> None:
        pcap, self.pcap = self.pcap, None
        if pcap is not None:
            pcap.close()

    def frames(self, logged: Logged) -> None:
        """Bus messages in bus order, as a wire log held them (``WireLog.take``): to the
        pcap, and decoded into the frame topics."""
        if self.pcap is not None:
            self.pcap.write(encode(logged), len(logged[0]))
        if self.decoder is not None:
            self.decoder.decode(decode(logged))
        elif self.pcap is None:
            raise ValueError("bus messages fed before the frames' configuration")

    def apply(self, batch: list[Any]) -> None:
        """A batch of entries (``emulator.recording.entries``), in order."""
        for entry in batch:
            kind, topic, t, payload = entry
            if kind == kinds.FRAMES:
                self.frames(payload)
            elif kind == kinds.JSON:
                self.json(topic, payload, t)
            elif kind == kinds.ESTIMATE:
                times, packed = payload
                for i in range(len(times)):
                    self.estimate(times[i], packed[i])
            elif kind == kinds.TRUTH:
                times, packed = payload
                for i in range(len(times)):
                    self.truth(times[i], packed[i])
            elif kind == kinds.POSE:
                frame, x, y, yaw = payload
                self.pose(topic, t, frame, x, y, yaw)
            elif kind == kinds.TRANSFORMS:
                self.transforms(topic, t, payload)
            elif kind == kinds.LOG_LINE:
                name, message, warning = payload
                self.line(topic, t, name, message, warning)
            elif kind == kinds.JSON_CHANNEL:
                self.json_channel(topic, payload)
            elif kind == kinds.FOXGLOVE_CHANNEL:
                self.foxglove_channel(topic, payload)
            elif kind == kinds.FRAMES_CONFIG:
                self.frames_config(payload)
            elif kind == kinds.CAPTURE_OPEN:
                self.capture_open(payload)
            elif kind == kinds.CAPTURE_CLOSE:
                self.capture_close()
            else:
                raise ValueError(f"unknown recording entry kind {kind!r} (topic {topic!r})")

    def close(self) -> dict[str, int]:
        """Closes the sinks (and a capture); the messages written per topic."""
        try:
            self.capture_close()
        finally:
            self.rec.close()
        return self.rec.counts


class InlineSink:
    """A feed's sink that writes in this process (the default; docs/recordings.md). A
    ``Feed`` calls its ``writer`` directly, entry by entry; ``send`` takes batches too."""

    def __init__(self, rec: Recorder) -> None:
        self.writer = Writer(rec)

    @property
    def port(self) -> int | None:
        return self.writer.rec.port

    def send(self, batch: list[Any]) -> None:
        self.writer.apply(batch)

    def close(self) -> dict[str, int]:
        return self.writer.close()
