"""One robot served to other processes: pacing, /dev/i2c-1, control channel, capture.

``robot-emu serve`` and ``robot-emu exec`` are thin wrappers around
:class:`ServedRobot`. Any object with an ``I2CBus`` and its ``VirtualClock``
can be served; the Emulator gives the control channel its faults, power and
truth as well.
"""

from __future__ import annotations

import logging
import os
import signal
import subprocess
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from emulator.bus import I2CBus, I2CMessage
from emulator.capture import PcapCapture
from emulator.clock import VirtualClock
from emulator.control import ENV_SOCKET, Controller, ControlServer
from emulator.devnode.pacing import Pacer
from emulator.devnode.server import DevnodeServer

log = logging.getLogger(__name__)


class ServedRobot:
    """A robot whose bus is /dev/i2c-``bus_number`` for programs run with :meth:`env`."""

    def __init__(
        self,
        bus: I2CBus,
        clock: VirtualClock,
        *,
        emulator: Any = None,
        capture: str | Path | None = None,
        control_path: str | Path | None = None,
        bus_number: int = 1,
        devnode: bool = True,
    ) -> None:
        self.bus = bus
        self.clock = clock
        self.emulator = emulator
        self.lock = threading.RLock()
        self.pacer = Pacer(clock, self.lock)
        self.controller = Controller(emulator, clock, pacer=self.pacer, lock=self.lock, bus=bus)
        # the control socket first (a path in use is refused before anything else exists),
        # then the devnode (without umockdev it fails before a capture file is made)
        self.control = ControlServer(self.controller, control_path)
        self.capture: PcapCapture | None = None
        self.devnode: DevnodeServer | None = None
        try:
            self.devnode = DevnodeServer(self.transfer, bus_number=bus_number) if devnode else None
            self.capture = PcapCapture(capture).attach(bus) if capture is not None else None
        except BaseException:
            self.close()
            raise
        self._started = False

    @classmethod
    def from_emulator(cls, emu: Any, **kw: Any) -> ServedRobot:
        return cls(emu.bus.i2c_bus, emu.clock, emulator=emu, **kw)

    def transfer(self, msgs: Sequence[I2CMessage]) -> list[bytes]:
        """A client's transaction: catch up with the wall clock, run it, pay its wire time."""
        try:
            with self.lock:
                self.pacer.sync()
                try:
                    return self.bus.transfer(msgs)
                finally:
                    if self.capture is not None:
                        self.capture.flush()  # readable by tshark while the robot runs
        finally:
            self.pacer.throttle()  # outside the lock: pacing and control go on meanwhile

    def start(self) -> ServedRobot:
        if not self._started:
            self.control.start()
            self.pacer.start()
            self._started = True
        return self

    def env(self, base: dict[str, str] | None = None) -> dict[str, str]:
        env = self.devnode.env(base) if self.devnode is not None else dict(os.environ if base is None else base)
        env[ENV_SOCKET] = str(self.control.path)
        return env

    def close(self) -> None:
        self.pacer.stop()
        self.control.close()
        if self.devnode is not None:
            self.devnode.close()
        if self.capture is not None:
            with self.lock:
                self.capture.close()

    def __enter__(self) -> ServedRobot:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()


def run_command(robot: ServedRobot, argv: Sequence[str], env: dict[str, str] | None = None) -> int:
    """Run ``argv`` against the served robot; its exit status (128 + N when killed by signal N)."""
    proc = subprocess.Popen(list(argv), env=robot.env(env))
    try:
        rc = proc.wait()
    except KeyboardInterrupt:
        proc.send_signal(signal.SIGINT)
        rc = proc.wait()
    return 128 - rc if rc < 0 else rc
