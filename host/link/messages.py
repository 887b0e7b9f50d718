"""The host link's reused ``i2c_msg`` objects (``MessageCache``), one cache per module address."""

from __future__ import annotations

import ctypes
from typing import Any

from smbus2 import i2c_msg


class MessageCache:
    """Reused ``i2c_msg`` objects for one address.

    The kernel (or the emulator's facade) only reads a write message's buffer and
    overwrites a read message's, and every ctypes buffer made per call costs time on
    the robot's CPU too (two per command, ~300 commands a second). What a read brought
    is taken through a ``c_char`` array over the read message's own buffer (``read_data``):
    the bytes ``bytes(msg)`` gives, without its foreign call (``ctypes.string_at``)."""

    def __init__(self, address: int) -> None:
        self.address = address
        self._reads: dict[int, i2c_msg] = {}
        self._read_views: dict[int, Any] = {}
        self._writes: dict[bytes, i2c_msg] = {}

    def write(self, frame: bytes) -> i2c_msg:
        msg = self._writes.get(frame)
        if msg is None:
            if len(self._writes) >= 64:  # changing speeds make new frames: stay small
                self._writes.clear()
            msg = self._writes[frame] = i2c_msg.write(self.address, frame)
        return msg

    def read(self, length: int) -> i2c_msg:
        msg = self._reads.get(length)
        if msg is None:
            msg = self._reads[length] = i2c_msg.read(self.address, length)
            # the message's buffer seen as an array of its length (the message keeps it alive)
            self._read_views[length] = ctypes.cast(
                msg.buf, ctypes.POINTER(ctypes.c_char * length)).contents
        return msg

    def read_data(self, length: int) -> bytes:
        """The bytes in the read message of ``length`` (``read(length)``), as ``bytes(msg)``."""
        data: bytes = self._read_views[length].raw
        return data
