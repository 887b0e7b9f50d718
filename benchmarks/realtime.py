"""Real-time factor of the default ``robot-emu run``: simulated seconds per wall second.

The host software drives the shipped 900 mm square at 100 mm/s on the default
emulated robot (``run_job(None, seed=0)``, exactly what ``robot-emu run`` does).
The figure is the best and the median of ``--repeat`` runs in this process, so
a busy machine shows as spread, not as a lower best.

``--breakdown`` adds one more run that times every clock event callback (physics
step, firmware tasks) by name; what is left is the host software, the host bus
and the slave engine answering requests. The timing wrappers cost a little, so
the breakdown run is slower than the measured ones and is not counted.

``--idle`` adds the idle figure: ``Emulator(seed=1).run_for(10.0)`` with no host (the
robot at rest, every firmware task and the 500 Hz physics still running), best and
median of ``--repeat``.

Usage: python benchmarks/realtime.py [--repeat N] [--breakdown] [--idle]
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import sys
import time
from collections import defaultdict

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import protocol  # noqa: E402
from emulator.clock import Event  # noqa: E402
from emulator.emulator import Emulator  # noqa: E402
from emulator.experiments.rig import HostRig, shipped_script  # noqa: E402
from emulator.experiments.run import run_job  # noqa: E402
from host.motion.script import load_script  # noqa: E402


def measure(repeat: int) -> list[tuple[float, float]]:
    """(simulated s, wall s) of ``repeat`` default runs."""
    out = []
    for _ in range(repeat):
        report, _rec = run_job(None, seed=0)
        out.append((report["sim_time_s"], report["wall_time_s"]))
    return out


def idle(repeat: int, sim_s: float = 10.0) -> list[float]:
    """Wall seconds of ``repeat`` idle runs of ``sim_s`` (no host: nothing on the bus)."""
    out = []
    for _ in range(repeat):
        emu = Emulator(seed=1)
        t0 = time.perf_counter()
        emu.run_for(sim_s)
        out.append(time.perf_counter() - t0)
    return out


def breakdown() -> tuple[float, float, dict[str, float]]:
    """One timed run: (simulated s, wall s, wall s per event callback name)."""
    spent: dict[str, float] = defaultdict(float)
    perf = time.perf_counter

    def timed(ev: Event) -> None:
        fn = ev.callback
        name = getattr(fn, "__qualname__", repr(fn))
        t0 = perf()
        try:
            fn()
        finally:
            spent[name] += perf() - t0  # callbacks never nest: the clock forbids re-entry

    lines = load_script(shipped_script())
    wall0 = perf()
    rig = HostRig(None, seed=0)
    clock = rig.emu.clock
    clock.run_event = timed  # the clock's profiling seam: every event, from the first
    rig.start()
    rig.run_script(lines)
    return clock.now(), perf() - wall0, dict(spent)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--breakdown", action="store_true", help="also time the event callbacks")
    ap.add_argument("--idle", action="store_true", help="also time 10 s of an idle robot")
    args = ap.parse_args()
    print(f"build: {protocol._native.BUILD} ({protocol._native.REASON})")
    runs = measure(args.repeat)
    factors = sorted(sim / wall for sim, wall in runs)
    sim = runs[0][0]
    walls = sorted(wall for _s, wall in runs)
    print(f"robot-emu run (square, seed 0): {sim:.1f} s simulated, wall {walls[0]:.3f} s best, "
          f"{statistics.median(walls):.3f} s median of {len(runs)}")
    print(f"real-time factor: {factors[-1]:.1f}x best, {statistics.median(factors):.1f}x median")
    if args.idle:
        walls_i = sorted(idle(args.repeat))
        print(f"idle robot, 10 s simulated (Emulator(seed=1).run_for(10.0)): wall "
              f"{walls_i[0]:.3f} s best, {statistics.median(walls_i):.3f} s median "
              f"({10.0 / walls_i[0]:.0f}x real time best)")
    if not args.breakdown:
        return
    sim_b, wall_b, spent = breakdown()
    print(f"\nbreakdown run: {sim_b:.1f} s simulated in {wall_b:.3f} s wall (with timing wrappers)")
    groups: dict[str, float] = defaultdict(float)
    for name, t in spent.items():
        groups[name.split(".")[0]] += t
    for name, t in sorted(spent.items(), key=lambda kv: -kv[1]):
        print(f"  {t:7.3f} s {100 * t / wall_b:5.1f} %  {name}")
    print("  by owner:")
    for name, t in sorted(groups.items(), key=lambda kv: -kv[1]):
        print(f"  {t:7.3f} s {100 * t / wall_b:5.1f} %  {name}")
    rest = wall_b - sum(spent.values())
    print(f"  {rest:7.3f} s {100 * rest / wall_b:5.1f} %  host software, host bus, slave engine, setup")
    events = sum(spent.values())
    # what the models cost on their own bounds the factor whatever the host costs
    print(f"\nthe emulator's own events: {1000 * events / sim_b:.1f} ms per simulated second, "
          f"so {sim_b / events:.0f}x real time at most with a host and bus that cost nothing")


if __name__ == "__main__":
    main()
