"""Rotation in place, the thesis's procedure (section 5.5.2), on the emulated robot.

n cycles: n = 1 is one turn of theta_d in the given direction; n > 1 turns to the
target, then (n - 1) times the opposite way and back. The robot brakes to rest before
every change of direction. The thesis read the final orientation from two markers on
the robot's axis; the emulator reads the true heading, and the true centre, whose
displacement the thesis also measured.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from emulator.experiments.metrics import Sample
from emulator.experiments.procedures import stop_options
from emulator.experiments.rig import HostRig, RigOptions
from host.motion.script import parse_script

Progress = Callable[[int, int], None]
DIRECTIONS = ("left", "right")
MODES = ("cycles", "turns")
# (A) braking, then this long at rest before each change of direction: the robot is at
# rest (the wheels stop within about 100 ms of the short brake, docs/plant.md)
SETTLE_MS = 500


def _noop(done: int, total: int) -> None:
    pass


@dataclass
class CyclePoint:
    """The robot at the target orientation after cycle ``cycle`` (1-based)."""

    cycle: int
    error_deg: float
    dx_mm: float
    dy_mm: float

    def as_dict(self) -> dict[str, Any]:
        return {"cycle": self.cycle, "error_deg": self.error_deg,
                "displacement_mm": [self.dx_mm, self.dy_mm]}


@dataclass
class RotateRun:
    seed: int
    final_error_deg: float
    dx_mm: float
    dy_mm: float
    cycles: list[CyclePoint]
    samples: list[Sample] = field(default_factory=list)
    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def as_dict(self) -> dict[str, Any]:
        return {"seed": self.seed, "final_error_deg": self.final_error_deg,
                "displacement_mm": [self.dx_mm, self.dy_mm],
                "cycles": [c.as_dict() for c in self.cycles]}


@dataclass
class RotateResult:
    angle_deg: float
    n: int
    speed_mm_s: float
    correction_factor: float
    direction: str
    mode: str
    runs: list[RotateRun]

    @property
    def errors_deg(self) -> list[float]:
        """Per cycle (mode "cycles") or per turn (mode "turns") of the first run."""
        return [c.error_deg for c in self.runs[0].cycles]

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "experiment": "rotate", "mode": self.mode, "angle_deg": self.angle_deg, "n": self.n,
            "speed_mm_s": self.speed_mm_s, "correction_factor": self.correction_factor,
            "direction": self.direction, "runs": [r.as_dict() for r in self.runs]}
        finals = [r.final_error_deg for r in self.runs]
        out["mean_final_error_deg"] = sum(finals) / len(finals)
        if len(self.runs) == 1:
            r = self.runs[0]
            out.update(final_error_deg=r.final_error_deg, displacement_mm=[r.dx_mm, r.dy_mm],
                       cycles=[c.as_dict() for c in r.cycles])
        if self.mode == "turns":
            out["errors_deg"] = self.errors_deg
        return out


def rotation_turns(n: int, direction: str, mode: str = "cycles") -> list[str]:
    """The turn commands of one run: ``"left"``/``"right"`` per turn."""
    other = "right" if direction == "left" else "left"
    if mode == "turns":
        return [direction] * n
    return [direction] + [other, direction] * (n - 1)


def _turn(rig: HostRig, way: str, angle_deg: float, speed_mm_s: float) -> list[Sample]:
    cmd = "LEFT" if way == "left" else "RIGHT"
    text = f"{cmd}({angle_deg:g}, {speed_mm_s:g})\nBRAKE()\nDELAY_MS({SETTLE_MS})\n"
    return rig.run_script(parse_script(text, "<rotate>")).samples


def _local_mm(x0: float, y0: float, h0: float, x: float, y: float) -> tuple[float, float]:
    dx, dy = x - x0, y - y0
    c, s = math.cos(h0), math.sin(h0)
    return (c * dx + s * dy) * 1000.0, (-s * dx + c * dy) * 1000.0


def rotate_run(angle_deg: float, n: int, speed_mm_s: float, correction_factor: float,
               direction: str, *, seed: int, scenario: Any = None, mode: str = "cycles",
               options: RigOptions | None = None, stop: str = "thesis") -> RotateRun:
    """One run on a fresh, calibrated robot. The error of a cycle is the true heading at
    the target minus the target (deg, CCW +); dx, dy of the centre in the start frame
    (x forward, y left). Mode "turns": n independent turns the same way, the error of
    each turn alone. ``stop``: "thesis" (default) turns at speed and brakes at the target,
    as the thesis's host did (it had no stopping algorithm, thesis 5.4.3); "ramped" uses
    this host's own loop, which slows into the target and lets the speed loops stop the
    wheels (their integrators then carry each turn about 1.3 deg on, at any speed,
    docs/fidelity.md)."""
    opts = stop_options(options, stop)
    rig = HostRig(scenario, seed=seed,
                  options=dataclasses.replace(opts, correction_factor=correction_factor))
    rig.start()
    x0, y0, h0 = rig.truth_pose()
    sign = 1.0 if direction == "left" else -1.0
    run = RotateRun(seed, 0.0, 0.0, 0.0, [], start_pose=(x0, y0, h0))
    h_before = h0
    turns = rotation_turns(n, direction, mode)
    for k, way in enumerate(turns):
        run.samples += _turn(rig, way, angle_deg, speed_mm_s)
        x, y, h = rig.truth_pose()
        if mode == "turns":
            err = math.degrees(h - h_before) - sign * angle_deg
            h_before = h
        elif k % 2 == 0:  # at the target orientation: the end of a cycle
            err = math.degrees(h - h0) - sign * angle_deg
        else:
            continue
        dx, dy = _local_mm(x0, y0, h0, x, y)
        run.cycles.append(CyclePoint(len(run.cycles) + 1, err, dx, dy))
    x, y, h = rig.truth_pose()
    run.dx_mm, run.dy_mm = _local_mm(x0, y0, h0, x, y)
    run.final_error_deg = (math.degrees(h - h0) - sign * angle_deg * (n if mode == "turns" else 1))
    return run


def rotate(angle_deg: float = 90.0, n: int = 4, speed_mm_s: float = 50.0,
           correction_factor: float = 1.04, direction: str = "left", *, seed: int = 0,
           runs: int = 1, scenario: Any = None, mode: str = "cycles",
           options: RigOptions | None = None, stop: str = "thesis",
           progress: Progress = _noop) -> RotateResult:
    """``runs`` runs of the thesis's rotation procedure (seeds seed .. seed + runs - 1)."""
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be 'left' or 'right', got {direction!r}")
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if n < 1 or runs < 1:
        raise ValueError(f"rotate needs n >= 1 cycles and runs >= 1 (got n={n}, runs={runs})")
    stop_options(options, stop)
    out = []
    for i in range(runs):
        out.append(rotate_run(angle_deg, n, speed_mm_s, correction_factor, direction,
                              seed=seed + i, scenario=scenario, mode=mode, options=options,
                              stop=stop))
        progress(i + 1, runs)
    return RotateResult(angle_deg, n, speed_mm_s, correction_factor, direction, mode, out)
