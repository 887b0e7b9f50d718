"""The clock of a robot served by ``robot-emu exec``/``serve``, read over its control socket.

Interpreted in the compiled build too (setup.py): a socket round trip per call, nothing a
compiler speeds up.
"""

from __future__ import annotations

import json
import os
import socket
from typing import Any

# the served robot's control socket, set by `robot-emu exec` / `serve` for the programs they
# run (emulator.control.ENV_SOCKET: the host never imports the emulator, a test pins both)
ENV_CONTROL_SOCKET = "ROBOT_EMU_CONTROL"


class ServedRobotClockError(RuntimeError):
    """The served robot's control socket could not be reached or refused a request."""


class ServedRobotClock:
    """The clock of a robot served by ``robot-emu exec``/``serve``, in its own virtual time.

    Opening it pauses the robot's pacing to the wall clock: from then on its time moves only
    with the bus's wire time and with ``sleep``, which asks the robot to advance. A program
    on the emulated /dev/i2c-1 that keeps time with this clock sees the modules' timing
    exactly, however loaded the machine is (the wall clock would add the scheduler's
    delays). ``close`` resumes the pacing. Requests are JSON lines on the control socket
    (emulator/control.py).
    """

    def __init__(self, path: str | None = None, timeout_s: float = 30.0) -> None:
        path = path or os.environ.get(ENV_CONTROL_SOCKET)
        if not path:
            raise ServedRobotClockError(f"no served robot: {ENV_CONTROL_SOCKET} is not set "
                                        "(run the program with `robot-emu exec -- ...`)")
        self.path = path
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._sock.settimeout(timeout_s)
        try:
            self._sock.connect(path)
        except OSError as e:
            self._sock.close()
            raise ServedRobotClockError(f"cannot reach the served robot at {path}: {e}") from None
        self._rfile = self._sock.makefile("rb")
        try:
            self._resume = not self._call("status")["paused"]
            self._call("pause")
        except ServedRobotClockError:
            self._rfile.close()
            self._sock.close()
            raise

    def _call(self, cmd: str, **fields: object) -> dict[str, Any]:
        try:
            self._sock.sendall((json.dumps({"cmd": cmd, **fields}) + "\n").encode())
            line = self._rfile.readline()
        except OSError as e:
            raise ServedRobotClockError(f"served robot at {self.path}: {cmd}: {e}") from None
        if not line:
            raise ServedRobotClockError(f"served robot at {self.path} closed the connection")
        reply = json.loads(line)
        if not reply.get("ok"):
            raise ServedRobotClockError(f"served robot at {self.path}: {reply.get('error')}")
        result: dict[str, Any] = reply["result"]
        return result

    def now(self) -> float:
        return float(self._call("status")["time_s"])

    def sleep(self, dt_s: float) -> None:
        if dt_s > 0:
            self._call("advance", seconds=dt_s)

    def close(self) -> None:
        """Give the robot back to the wall clock (when it was paced before), then disconnect."""
        try:
            if self._resume:
                self._call("resume")
        finally:
            self._rfile.close()
            self._sock.close()

    def __enter__(self) -> ServedRobotClock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
