"""``ProtocolClient``: the blocking driver of the link's rules (``host.link.rules``).

It does what the rules ask over an smbus2-compatible bus (``smbus2.SMBus(1)`` on the robot,
the emulator's facade in tests) and a clock that sleeps the ready times.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from host.clock import Clock
from host.link.actions import DONE, SLEEP, WRITE, Bus
from host.link.driver import LinkDriver
from host.link.limits import LinkLimits, link_limits
from protocol.answers import fields_of


class ProtocolClient(LinkDriver):
    """``client.ask(name, fields)``: one command over a blocking bus, its named answer."""

    def __init__(self, bus: Bus, address: int, clock: Clock, *, limits: LinkLimits | None = None,
                 version: int | None = None, **limit: float) -> None:
        """``limit``: any of ``LinkLimits``' by name (``max_rereads=20``), over ``limits``."""
        super().__init__(bus, address, link_limits(limits, limit), version)
        self.clock = clock
        # the bound method, looked up once (a compiled call of a method of a protocol-typed
        # object looks it up and binds it every time): bound again if ``bus`` is replaced
        self._rdwr_bus = bus
        self._rdwr_fn: Callable[..., None] = bus.i2c_rdwr

    def ask(self, name: str, fields: dict[str, Any]) -> Any:
        """Send command ``name`` with its request ``fields``; its answer (``protocol.answers``)."""
        rules = self.rules
        msgs = self._msgs
        if self.bus is not self._rdwr_bus:
            self._rdwr_bus, self._rdwr_fn = self.bus, self.bus.i2c_rdwr
        rdwr = self._rdwr_fn
        action, arg = rules.start(name, fields)
        while action != DONE:
            if action == SLEEP:
                self.clock.sleep(arg)
                action, arg = rules.step(None)
                continue
            try:
                rdwr(msgs.write(arg) if action == WRITE else msgs.read(arg))
            except OSError as exc:
                action, arg = rules.fail(exc)
                continue
            action, arg = rules.step(None if action == WRITE else msgs.read_data(arg))
        return arg

    def call(self, name: str, **fields: Any) -> dict[str, Any]:
        """Send one command and return its decoded response fields by name."""
        return fields_of(self.ask(name, fields))
