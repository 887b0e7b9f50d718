"""The asyncio driver of the link rules (``host.link_rules.LinkRules``)."""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any

from host.link_rules import DONE, SLEEP, WRITE, Bus, LinkRules, LinkStats, Rules
from host.messages import MessageCache
from protocol import Command


class AsyncProtocolClient:
    """``await client.call(name, **fields)``: one command, the rules of ``ProtocolClient``.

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

    The rules are ``self.link``, a ``LinkRules`` (composed, not inherited: the compiled
    rules stay a final native class); ``address``, ``stats`` and ``version`` are its.
    """

    def __init__(
        self, bus: Bus, address: int, *, offload: bool = False, spin_below_s: float = 0.0,
        **limits: Any,
    ) -> None:
        """``limits``: ``max_rereads``, ``max_busy_retries``, ``busy_retry_s``,
        ``max_resends``, ``version``, ``max_read_resends``, as for ``ProtocolClient``."""
        self.link = LinkRules(address, **limits)
        self.bus = bus
        self.offload = offload
        self.spin_below_s = spin_below_s
        self._msgs = MessageCache(address)
        self._lock: asyncio.Lock | None = None
        self._gen: Rules | None = None  # the running rules (None: start a new one)

    @property
    def address(self) -> int:
        return self.link.address

    @property
    def stats(self) -> LinkStats:
        return self.link.stats

    @property
    def version(self) -> int | None:
        """The protocol version the module speaks; None until discovery."""
        return self.link.version

    @property
    def on_rejected(self) -> list[Callable[[str, dict[str, Any], bool], None]]:
        """The rules' listeners for answers a host check refused (as ``ProtocolClient``)."""
        return self.link.on_rejected

    def note_rejected(self, command: str, fields: dict[str, Any], gave_up: bool = False) -> None:
        """Report an answer a host check refused (as ``ProtocolClient.note_rejected``)."""
        self.link.note_rejected(command, fields, gave_up)

    def _restart(self) -> Rules:
        gen = self._gen = self.link.rules()
        next(gen)
        return gen

    async def call(self, name: str, **fields: Any) -> dict[str, Any]:
        """Send one command and return its decoded response fields."""
        if self._lock is None:
            self._lock = asyncio.Lock()
        async with self._lock:
            return await self._run(name, fields)

    async def _run(self, name: str, fields: dict[str, Any]) -> dict[str, Any]:
        link = self.link
        msgs = self._msgs
        request: tuple[Any, ...] = (name, fields)
        first = link.first_try(name, fields)
        if first is not None:  # the usual exchange, without the rules generator
            cmd, read_len, frame = first
            await self._first_rdwr(msgs.write(frame), cmd, "request")
            await self._sleep(cmd.ready_time_s)
            await self._first_rdwr(msgs.read(read_len), cmd, "response")
            answer = link.first_answer(cmd, msgs.read_data(read_len))
            if answer is not None:
                return answer
            # the rules take it from here (the buffer still holds what was read)
            request = (name, fields, msgs.read_data(read_len))
        gen = self._gen or self._restart()
        try:
            action, arg = gen.send(request)
            while action != DONE:
                if action == SLEEP:
                    await self._sleep(arg)
                    action, arg = gen.send(None)
                    continue
                msg = msgs.write(arg) if action == WRITE else msgs.read(arg)
                try:
                    await self._rdwr(msg)
                except OSError as exc:
                    action, arg = gen.throw(exc)
                    continue
                action, arg = gen.send(None if action == WRITE else msgs.read_data(arg))
        except BaseException:
            self._gen = None  # the rules ended, or the task was cancelled mid-exchange
            raise
        result: dict[str, Any] = arg
        return result

    async def _sleep(self, dt_s: float) -> None:
        if dt_s < self.spin_below_s:
            await _spin(dt_s)
        else:
            await asyncio.sleep(dt_s)

    async def _first_rdwr(self, msg: Any, cmd: Command, during: str) -> None:
        """A first try's transfer (``LinkRules.first_try``): a bus error raises as the rules say."""
        try:
            await self._rdwr(msg)
        except OSError as exc:
            raise self.link.bus_error(exc, cmd, during) from None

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
