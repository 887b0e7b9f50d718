"""Request + response round trips per second through the smbus2 facade.

A test slave built on the real slave engine answers IDENTIFY (3-byte request,
9-byte response) for each round trip: one I2C_RDWR with a write and a read
message, as the host's link layer issues it at 100 kHz, with the link layer's reused
``i2c_msg`` objects (``host.link.MessageCache``).

``--count N`` runs exactly N round trips instead (for instruction counts under
callgrind, which a wall-clock deadline would make depend on the machine's speed).

Usage: python benchmarks/bus.py [--seconds S | --count N]
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import protocol  # noqa: E402
from emulator.bus import I2CBus  # noqa: E402
from emulator.clock import VirtualClock  # noqa: E402
from emulator.firmware.base import FirmwareModel  # noqa: E402
from emulator.smbus import SMBus  # noqa: E402
from host.link import MessageCache  # noqa: E402


class BenchSlave(FirmwareModel):
    """A sensor-shaped module whose only real command is IDENTIFY (from the base)."""

    MODULE = protocol.Module.SENSOR


def _answer_nothing(self: BenchSlave, **_fields: object) -> None:
    return None


# every module-specific command answers nothing (class attributes, not a __getattr__: that
# would slow down every attribute lookup the engine makes on an interpreted module)
for _cmd in protocol.commands_of(protocol.Module.SENSOR).values():
    if not hasattr(BenchSlave, "cmd_" + _cmd.name.lower()):
        setattr(BenchSlave, "cmd_" + _cmd.name.lower(), _answer_nothing)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="wall time to measure for")
    ap.add_argument("--count", type=int, default=0,
                    help="run exactly this many round trips (rounded up to 1000s), ignore --seconds")
    args = ap.parse_args()

    clock = VirtualClock()
    bus = I2CBus(clock)
    slave = BenchSlave(clock, powered=True)
    bus.attach(slave.address, slave.slave)
    clock.sleep(1.0)
    smb = SMBus(bus)
    req = protocol.request("IDENTIFY")
    size = protocol.command("IDENTIFY").response_frame_size

    msgs = MessageCache(protocol.SENSOR_ADDRESS)

    def round_trip() -> bytes:
        w = msgs.write(req)
        r = msgs.read(size)
        smb.i2c_rdwr(w, r)
        return msgs.read_data(size)  # bytes(r), as the link takes them

    assert protocol.parse_response("IDENTIFY", round_trip())["module"] == protocol.ModuleId.SENSOR
    n = 0
    t0 = time.perf_counter()
    deadline = t0 + args.seconds
    while True:
        for _ in range(1000):
            round_trip()
        n += 1000
        if (n >= args.count) if args.count else time.perf_counter() >= deadline:
            break
    wall = time.perf_counter() - t0
    sim = clock.now() - 1.0
    print(f"round trips: {n}  wall: {wall:.2f} s  -> {n / wall:,.0f} round trips/s")
    print(f"virtual bus time per round trip at 100 kHz: {sim / n * 1e6:.0f} us "
          f"({sim / wall:.1f}x real time)")
    print(f"target: >= 100,000 round trips/s on one core ({protocol._native.BUILD} build)")


if __name__ == "__main__":
    main()
