"""The link's reused i2c_msg objects, and the small values the motion loop makes per tick."""

from __future__ import annotations

import copy
import ctypes
import pickle

import pytest
from smbus2 import i2c_msg

from host.link import MessageCache
from host.localization import OdometryStep, Pose
from host.motion.interfaces import EncoderReading, ImuReading
from host.plausibility import EncoderSample


@pytest.mark.parametrize("data", [b"\x01\x05ABCDE\x0f", bytes(range(12)), b"\xff" * 4])
def test_read_data_is_what_bytes_of_the_message_gives(data: bytes) -> None:
    cache = MessageCache(0x11)
    msg = cache.read(len(data))
    assert isinstance(msg, i2c_msg) and cache.read(len(data)) is msg  # reused
    ctypes.memmove(msg.buf, data, len(data))  # what the kernel does on the robot
    assert cache.read_data(len(data)) == bytes(msg) == data
    ctypes.memmove(msg.buf, bytes(len(data)), len(data))  # the next transfer overwrites it
    assert cache.read_data(len(data)) == bytes(msg) == bytes(len(data))


VALUES = [
    (Pose, (1.0, -2.5, 0.25)),
    (OdometryStep, (0.5, 0.75)),
    (EncoderReading, ((1, 2, 3, 4), 120, 1)),
    (ImuReading, ((0.0, 0.1, -0.2), (0.0, 0.0, 1.0), 7)),
    (EncoderSample, (0, 120, (1, 2, 3, 4), 1.0, 1.001)),
]


@pytest.mark.parametrize(("cls", "args"), VALUES)
def test_frozen_values_behave_like_the_frozen_dataclasses_they_were(cls: type, args: tuple) -> None:
    v = cls(*args)
    names = cls.FIELDS
    assert tuple(getattr(v, n) for n in names) == args
    assert v == cls(*args) and hash(v) == hash(cls(*args))
    assert v != cls(*args[:-1], 99) and v != args
    assert repr(v) == f"{cls.__name__}(" + ", ".join(f"{n}={a!r}" for n, a in zip(names, args, strict=True)) + ")"
    assert pickle.loads(pickle.dumps(v)) == v and copy.deepcopy(v) == v
    assert cls(**dict(zip(names, args, strict=True))) == v  # keywords, as the dataclass took


def test_an_encoder_sample_in_another_epoch() -> None:
    s = EncoderSample(0, 120, (1, 2, 3, 4), 1.0, 1.001)
    assert s.with_epoch(0) is s
    assert s.with_epoch(2) == EncoderSample(2, 120, (1, 2, 3, 4), 1.0, 1.001)
