"""``AsyncProtocolClient``: the asyncio driver of the link's rules (``host.link.rules``)."""

from __future__ import annotations

import asyncio
from typing import Any

from host.link.actions import DONE, SLEEP, WRITE, Bus
from host.link.driver import LinkDriver
from host.link.limits import LinkLimits, link_limits
from protocol.answers import fields_of


class AsyncProtocolClient(LinkDriver):
    """``await client.ask(name, fields)``: one command, the rules of ``ProtocolClient``.

    Exchanges of one client are serialised (a lock): a module holds one answer, so a
    second request between another task's write and read would replace it. Use one
    client per module address.

    ``offload=True`` runs each blocking ``i2c_rdwr`` in the loop's default executor
    (a thread), so the loop keeps running while the bytes are on the wire. The
    default runs it inline: one transaction blocks the loop for its wire time
    (0.3-1.3 ms at 100 kHz), about what a thread hand-off saves (docs/async.md has
    the figures). Never offload under ``emulator.aio.VirtualTimeLoop``: the emulated
    bus is in memory, and threads run in real time.

    A real loop sleeps in whole milliseconds (epoll), so the 50 us ready time becomes
    about 1 ms. ``spin_below_s`` (say 0.002 on the robot) makes shorter waits a
    yielding spin instead (``await asyncio.sleep(0)`` until ``loop.time()`` reaches
    the deadline): other tasks still run, the wait ends on time. Keep it 0 under
    ``VirtualTimeLoop``, whose time moves only when the loop would otherwise sleep.
    """

    def __init__(self, bus: Bus, address: int, *, offload: bool = False, spin_below_s: float = 0.0,
                 limits: LinkLimits | None = None, version: int | None = None, **limit: float) -> None:
        """``limit``: any of ``LinkLimits``' by name (``max_rereads=20``), over ``limits``."""
        super().__init__(bus, address, link_limits(limits, limit), version)
        self.offload = offload
        self.spin_below_s = spin_below_s
        self._lock: asyncio.Lock | None = None

    async def ask(self, name: str, fields: dict[str, Any]) -> Any:
        """Send command ``name`` with its request ``fields``; its answer (``protocol.answers``)."""
        if self._lock is None:
            self._lock = asyncio.Lock()
        rules = self.rules
        msgs = self._msgs
        async with self._lock:
            action, arg = rules.start(name, fields)
            while action != DONE:
                if action == SLEEP:
                    await self._sleep(arg)
                    action, arg = rules.step(None)
                    continue
                try:
                    await self._rdwr(msgs.write(arg) if action == WRITE else msgs.read(arg))
                except OSError as exc:
                    action, arg = rules.fail(exc)
                    continue
                action, arg = rules.step(None if action == WRITE else msgs.read_data(arg))
            return arg

    async def call(self, name: str, **fields: Any) -> dict[str, Any]:
        """Send one command and return its decoded response fields by name."""
        return fields_of(await self.ask(name, fields))

    async def _sleep(self, dt_s: float) -> None:
        if dt_s < self.spin_below_s:
            await _spin(dt_s)
        else:
            await asyncio.sleep(dt_s)

    async def _rdwr(self, msg: Any) -> None:
        if self.offload:
            await asyncio.get_running_loop().run_in_executor(None, self.bus.i2c_rdwr, msg)
        else:
            self.bus.i2c_rdwr(msg)


async def _spin(dt_s: float) -> None:
    loop = asyncio.get_running_loop()
    deadline = loop.time() + dt_s
    while loop.time() < deadline:
        await asyncio.sleep(0)
