"""Async host code: the link and module drivers for an asyncio program.

``AsyncProtocolClient`` runs the same link rules as ``host.link.ProtocolClient``
(``host.link.rules.LinkRules``: re-reads, BUSY retries, resends, counters, typed
errors); its ready-time waits are ``await asyncio.sleep``, so other tasks run
meanwhile. It works on the real robot over ``smbus2.SMBus(1)`` in a normal
event loop, and against the emulator in ``emulator.aio.VirtualTimeLoop``; it
imports nothing of the emulator. See docs/async.md.
"""

from host.aio.drivers import (
    AsyncBatteryMonitor,
    AsyncModuleDriver,
    AsyncMotorController,
    AsyncSensorModule,
)
from host.link.aio import AsyncProtocolClient

__all__ = [
    "AsyncBatteryMonitor",
    "AsyncModuleDriver",
    "AsyncMotorController",
    "AsyncProtocolClient",
    "AsyncSensorModule",
]
