"""Pacing one robot's virtual time to the wall clock, for clients in other processes.

In process the simulation runs as fast as the CPU allows; a program on the
emulated /dev/i2c-1 lives in real time, so here the virtual clock follows the
wall clock: a background loop advances it in small steps, and every bus
transaction first catches up to "now". A transaction then advances virtual
time by its wire time, as everywhere; when that puts virtual time ahead of
the wall clock by more than a little, the transaction's caller sleeps the
lead off, so a client sees a bus no faster than the real one.

All access to the robot goes through ``lock``: the umockdev handler thread,
the control channel and the pacing loop never run the simulation at once.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

from emulator.clock import NS_PER_S, VirtualClock

log = logging.getLogger(__name__)


class Pacer:
    """Keeps ``clock`` at wall-clock time since ``start``, except while paused."""

    def __init__(
        self,
        clock: VirtualClock,
        lock: threading.RLock | None = None,
        *,
        step_s: float = 0.001,
        max_lead_s: float = 0.002,
        max_catch_up_s: float = 0.050,
        wall: Callable[[], float] = time.monotonic,
    ) -> None:
        self.clock = clock
        self.lock = lock if lock is not None else threading.RLock()
        self.step_s = step_s
        self.max_lead_s = max_lead_s
        # one sync never runs more than this much simulation, so the lock is
        # released often even when the simulation is slower than real time
        self.max_catch_up_ns = int(max_catch_up_s * NS_PER_S)
        self._wall = wall
        self._anchor_wall = wall()
        self._anchor_ns = clock.now_ns()
        self._paused = False
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- time ------------------------------------------------------------------------
    def target_ns(self) -> int:
        """Virtual time that corresponds to the wall clock now."""
        return self._anchor_ns + int((self._wall() - self._anchor_wall) * NS_PER_S)

    def sync(self) -> None:
        """Advance the clock towards the wall clock. The caller holds ``lock``."""
        if self._paused:
            return
        now = self.clock.now_ns()
        target = self.target_ns()
        if target > now:
            self.clock.advance_to_ns(min(target, now + self.max_catch_up_ns))

    def lead_s(self) -> float:
        """How far virtual time is ahead of the wall clock (0 while paused)."""
        if self._paused:
            return 0.0
        return (self.clock.now_ns() - self.target_ns()) / NS_PER_S

    def throttle(self) -> None:
        """Called without the lock after a transaction: sleep off a lead over the wall clock."""
        lead = self.lead_s()
        if lead > self.max_lead_s:
            time.sleep(lead)

    # -- pause / resume ----------------------------------------------------------------
    @property
    def paused(self) -> bool:
        return self._paused

    def pause(self) -> None:
        """Freeze the world: the clock stops following the wall clock (bus wire time still counts)."""
        with self.lock:
            self.sync()
            self._paused = True

    def resume(self) -> None:
        with self.lock:
            self._anchor_wall = self._wall()
            self._anchor_ns = self.clock.now_ns()
            self._paused = False

    # -- background loop -------------------------------------------------------------
    def start(self) -> None:
        if self._thread is not None:
            return
        self.resume()  # virtual time starts following the wall clock from here
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="robot-pacer", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
            self._thread = None

    def _run(self) -> None:
        while not self._stop.wait(self.step_s):
            try:
                with self.lock:
                    self.sync()
            except Exception:  # a broken model must not kill pacing silently
                log.exception("simulation step failed; pacing stopped")
                return
