"""``ProtocolClient``: the blocking driver of the link's rules (``host.link``).

It runs ``host.link_rules.LinkRules`` over an smbus2-compatible bus (``smbus2.SMBus(1)`` on
the robot, the emulator's facade in tests) and a clock that sleeps the ready times.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import protocol
from host.clock import Clock
from host.link_rules import DONE, SLEEP, WRITE, Bus, LinkRules
from host.messages import MessageCache


class ProtocolClient(LinkRules):
    """The blocking driver of ``LinkRules``: an smbus2-compatible bus and a clock."""

    def __init__(
        self,
        bus: Bus,
        address: int,
        clock: Clock,
        *,
        max_rereads: int = 3,
        max_busy_retries: int = 20,
        busy_retry_s: float = 100e-6,
        max_resends: int = 2,
        version: int | None = None,
        max_read_resends: int = 5,
    ) -> None:
        # the rules' keywords spelled out again: mypyc passes ``super().__init__(address,
        # **limits)`` wrongly (the dict as the first limit: "int object expected; got dict")
        super().__init__(address, max_rereads=max_rereads, max_busy_retries=max_busy_retries,
                         busy_retry_s=busy_retry_s, max_resends=max_resends, version=version,
                         max_read_resends=max_read_resends)
        self.bus = bus
        self.clock = clock
        self._msgs = MessageCache(address)
        # the bound method, looked up once: two bus calls per command (a compiled call of
        # a method of a protocol-typed object looks it up and binds it every time)
        self._rdwr_bus = bus
        self._rdwr_fn: Callable[..., None] = bus.i2c_rdwr

    def _rdwr(self) -> Callable[..., None]:
        """``self.bus.i2c_rdwr``, bound again only when ``bus`` was replaced."""
        if self.bus is not self._rdwr_bus:
            self._rdwr_bus = self.bus
            self._rdwr_fn = self.bus.i2c_rdwr
        return self._rdwr_fn

    def call(self, name: str, **fields: Any) -> dict[str, Any]:
        """Send one command and return its decoded response fields."""
        return self.call_fields(name, fields)

    def call_fields(self, name: str, fields: dict[str, Any]) -> dict[str, Any]:
        """``call`` with the request fields as a dict (the drivers' way: a compiled call
        with ``**fields`` goes through the generic Python call)."""
        first = self._first_read(name, fields)
        if first is None:
            return self._by_rules((name, fields))
        cmd, raw = first
        answer = self.first_answer(cmd, raw)
        if answer is not None:
            return answer
        return self._by_rules((name, fields, raw))  # the rules take it from here

    def call_values(self, name: str, fields: dict[str, Any]) -> tuple[Any, ...]:
        """``call_fields`` with the response as its values in the packed order, arrays spread
        out (``protocol.Layout.values``): no dict, for the reads of every tick."""
        first = self._first_read(name, fields)
        if first is not None:
            values = self.first_values(first[0], first[1])
            if values is not None:
                return values
            result = self._by_rules((name, fields, first[1]))
        else:
            result = self._by_rules((name, fields))
        return tuple(protocol.command(name).response_layout.flatten(result))

    def _first_read(self, name: str, fields: dict[str, Any]) -> tuple[protocol.Command, bytes] | None:
        """The usual exchange's first try without the rules generator (``first_try``): the
        command and what was read; None when the rules make the exchange from the start."""
        first = self.first_try(name, fields)
        if first is None:
            return None
        rdwr = self._rdwr()
        msgs = self._msgs
        cmd, read_len, frame = first
        try:
            rdwr(msgs.write(frame))
        except OSError as exc:
            raise self.bus_error(exc, cmd, "request") from None
        self.clock.sleep(cmd.ready_time_s)
        try:
            rdwr(msgs.read(read_len))
        except OSError as exc:
            raise self.bus_error(exc, cmd, "response") from None
        return cmd, msgs.read_data(read_len)

    def _by_rules(self, request: tuple[Any, ...]) -> dict[str, Any]:
        """The exchange by the rules generator: ``(name, fields)``, or ``(name, fields, raw)``
        to go on from a first try's answer."""
        rdwr = self._rdwr()
        msgs = self._msgs
        gen = self._gen or self._restart()
        send = gen.send
        try:
            action, arg = send(request)
            while action != DONE:
                if action == SLEEP:
                    self.clock.sleep(arg)
                    action, arg = send(None)
                    continue
                msg = msgs.write(arg) if action == WRITE else msgs.read(arg)
                try:
                    rdwr(msg)
                except OSError as exc:
                    action, arg = gen.throw(exc)
                    continue
                action, arg = send(None if action == WRITE else msgs.read_data(arg))
        except BaseException:
            self._gen = None  # the rules ended, or this exchange was abandoned half-way
            raise
        result: dict[str, Any] = arg
        return result
