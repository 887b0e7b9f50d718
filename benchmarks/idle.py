"""What an idle robot costs: the full emulated robot at rest, nobody reading the bus.

This is the situation of ``await asyncio.sleep(60.0)`` against the emulator
(issue 18): every event of the virtual minute runs, none of it is observed. The
figure is the wall time of ``--seconds`` of virtual time, with the sensor module
demand-driven (the default) and eager (the module's ``eager`` switch: every chip sample
computed when the firmware reads it), and, with ``--breakdown``, the events per
simulated second and their wall time by callback (the clock's ``run_event`` seam).

Usage: python benchmarks/idle.py [--seconds S] [--repeat N] [--breakdown]
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time
from collections import defaultdict

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from emulator import Emulator  # noqa: E402
from emulator.clock import Event  # noqa: E402

MODES = {"demand-driven": False, "eager": True}


def _robot(eager: bool) -> Emulator:
    emu = Emulator(seed=1)
    emu.modules["sensor_module"].eager = eager
    return emu


def idle_wall_s(eager: bool, seconds: float) -> float:
    emu = _robot(eager)
    emu.run_for(0.3)  # boot
    t0 = time.perf_counter()
    emu.run_for(seconds)
    return time.perf_counter() - t0


class _Tally:
    """The clock's ``run_event`` runner: runs each event, counting it and its wall time by
    callback name."""

    def __init__(self) -> None:
        self.events: dict[str, int] = defaultdict(int)
        self.wall_s: dict[str, float] = defaultdict(float)

    def __call__(self, ev: Event) -> None:
        name = getattr(ev.callback, "__qualname__", repr(ev.callback))
        t0 = time.perf_counter()
        ev.callback()
        self.wall_s[name] += time.perf_counter() - t0
        self.events[name] += 1


def breakdown(eager: bool, seconds: float) -> dict[str, tuple[int, float]]:
    """(events, wall s) per callback name over ``seconds`` of idle virtual time."""
    emu = _robot(eager)
    emu.run_for(0.3)
    tally = _Tally()
    emu.clock.run_event = tally
    emu.run_for(seconds)
    return {k: (n, tally.wall_s[k]) for k, n in tally.events.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--breakdown", action="store_true", help="events and time per callback")
    args = ap.parse_args()
    for mode, eager in MODES.items():
        walls = sorted(idle_wall_s(eager, args.seconds) for _ in range(args.repeat))
        print(f"{mode:>13}: {args.seconds:g} s idle in {walls[0]:.3f} s wall best, "
              f"{walls[len(walls) // 2]:.3f} s median of {len(walls)} "
              f"({args.seconds / walls[0]:.0f}x real time)")
    if not args.breakdown:
        return
    for mode, eager in MODES.items():
        spent = breakdown(eager, args.seconds)
        total = sum(t for _n, t in spent.values())
        print(f"\n{mode}: events per simulated second and wall ms per simulated second")
        for name, (n, t) in sorted(spent.items(), key=lambda kv: -kv[1][1]):
            print(f"  {n / args.seconds:8.1f} /s  {1000 * t / args.seconds:7.3f} ms/s  {name}")
        print(f"  {'':8}     {1000 * total / args.seconds:7.3f} ms/s  all events")


if __name__ == "__main__":
    main()
