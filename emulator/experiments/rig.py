"""The host software driving one emulated robot, with the truth recorded beside its estimate.

Everything the host does goes through ``emu.bus``, ``emu.clock`` and ``emu.gpio``
exactly as on the robot; only the recording of the truth reaches into the
emulator, and the host never sees it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Any

from emulator.emulator import Emulator
from emulator.experiments.metrics import Sample
from emulator.faults.oracle import mark_host_rejected
from host.errors import HostError
from host.gpio import adapt_power_switches
from host.localization import Pose
from host.motion import MissionAborted, MotionConfig, ScriptLine, TickRecord
from host.motion.script import load_script
from host.robot import Robot, one_line
from host.robot_constants import GYRO_CALIBRATION_SAMPLES, MADGWICK_BETA, TURN_CORRECTION_FACTOR

FaultSpec = tuple[str, dict[str, Any]]
TickObserver = Callable[[TickRecord, tuple[float, float, float]], None]

RIG_OBSERVERS: list[Callable[[HostRig], None]] = []
"""Called with every HostRig once it is built (how ``--record`` finds the robots of a run)."""


def shipped_script(name: str = "square.txt") -> Path:
    import importlib.resources

    return Path(str(importlib.resources.files("host.scripts").joinpath(name)))


@dataclass
class RigOptions:
    method: str = "thesis"
    correction_factor: float = TURN_CORRECTION_FACTOR
    beta: float = MADGWICK_BETA
    calibration_samples: int = GYRO_CALIBRATION_SAMPLES
    sample_every_s: float = 0.1
    motion: MotionConfig | None = None  # the host's motion loop settings (None: its defaults)
    power_loss_policy: str | None = None  # "resume" / "abort"; None: the motion config's


@dataclass
class RunRecord:
    samples: list[Sample] = field(default_factory=list)
    start_pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sim_start_s: float = 0.0
    sim_end_s: float = 0.0
    wall_s: float = 0.0
    outcome: str = "completed"  # or "aborted"
    reason: str | None = None  # why it was aborted, one line
    startup_nacks: dict[str, int] = field(default_factory=dict)
    """NACKs per link ("motor", "sensor") while the host started: its polls of booting modules."""


class HostRig:
    """One emulated robot plus the host software, started and calibrated."""

    def __init__(
        self,
        scenario: Any = None,
        *,
        seed: int = 0,
        faults: Sequence[FaultSpec] = (),
        options: RigOptions | None = None,
    ) -> None:
        self.options = options or RigOptions()
        self.emu = Emulator(scenario, seed=seed)
        for kind, params in faults:
            self.emu.faults.apply(kind, params)
        self.robot = Robot(self.emu.bus, self.emu.clock, adapt_power_switches(self.emu.gpio))
        self.true_rejected: dict[int, int] = {}  # answers the host found wrong that were not corrupted
        for drv in (self.robot.motor, self.robot.sensors):  # the fault oracle's host_rejected
            drv.client.on_rejected.append(partial(self._host_rejected, drv.client.address))
        self.started = False
        self.startup_nacks: dict[str, int] = {}
        self.tick_observers: list[TickObserver] = []
        """Called on every tick of the host's motion loop with the estimate in the world frame."""
        for observe in list(RIG_OBSERVERS):
            observe(self)

    def _host_rejected(self, address: int, command: str, fields: dict[str, Any], gave_up: bool) -> None:
        if not mark_host_rejected(self.emu.faults.log, address, command, fields) and not gave_up:
            self.true_rejected[address] = self.true_rejected.get(address, 0) + 1

    def start(self) -> None:
        try:
            self.robot.start()
        finally:
            self.startup_nacks = {name: drv.client.stats.nacks for name, drv in
                                  (("motor", self.robot.motor), ("sensor", self.robot.sensors))}
        self.robot.calibrate(self.options.calibration_samples)
        self.started = True

    def truth_pose(self) -> tuple[float, float, float]:
        x, y, h = self.emu.truth.pose
        return float(x), float(y), float(h)

    def run_script(
        self,
        lines: Iterable[ScriptLine] | Path | str,
        *,
        on_line: Callable[[int], None] | None = None,
        allow_abort: bool = False,
    ) -> RunRecord:
        """Run a motion script; the estimate is mapped into the world frame at the run's start.

        A run the host aborts raises ``MissionAborted`` (robot stopped), or with
        ``allow_abort`` comes back as a record with ``outcome`` "aborted" and the reason."""
        script = load_script(Path(lines)) if isinstance(lines, (str, Path)) else list(lines)
        if not self.started:
            try:
                self.start()
            except HostError as exc:  # the robot cannot even start: an aborted run
                self.robot.stop()
                if not allow_abort:
                    raise
                now = self.emu.clock.now()
                x, y, h = self.truth_pose()
                return RunRecord([Sample(now, x, y, h, x, y, h)], (x, y, h), now, now,
                                 outcome="aborted", reason=one_line(exc),
                                 startup_nacks=self.startup_nacks)
        rec = RunRecord(start_pose=self.truth_pose(), sim_start_s=self.emu.clock.now(),
                        startup_nacks=self.startup_nacks)
        x0, y0, h0 = rec.start_pose
        c0, s0 = math.cos(h0), math.sin(h0)
        every = self.options.sample_every_s
        last_line = [-1]

        def world(p: Pose) -> tuple[float, float, float]:
            ex, ey = p.x_mm / 1000.0, p.y_mm / 1000.0
            return x0 + c0 * ex - s0 * ey, y0 + s0 * ex + c0 * ey, h0 + p.heading_rad

        def on_tick(tr: TickRecord) -> None:
            if not rec.samples or tr.t_s - rec.samples[-1].t_s >= every - 1e-9:
                rec.samples.append(Sample(tr.t_s, *world(tr.pose), *self.truth_pose()))
            if self.tick_observers:
                w = world(tr.pose)
                for observe in self.tick_observers:
                    observe(tr, w)
            if on_line is not None and tr.line != last_line[0]:
                last_line[0] = tr.line
                on_line(tr.line)

        t0 = time.perf_counter()
        cfg = self.options.motion or MotionConfig()
        if self.options.power_loss_policy is not None:
            cfg = replace(cfg, power_loss_policy=self.options.power_loss_policy)
        result = self.robot.run_mission(script, method=self.options.method,
                                        correction_factor=self.options.correction_factor,
                                        beta=self.options.beta, config=cfg, on_tick=on_tick)
        pose, rec.outcome, rec.reason = result.pose, result.outcome, result.reason
        if rec.reason is not None and not allow_abort:
            raise MissionAborted(rec.reason)
        rec.wall_s = time.perf_counter() - t0
        rec.sim_end_s = self.emu.clock.now()
        rec.samples.append(Sample(rec.sim_end_s, *world(pose), *self.truth_pose()))
        return rec

    def link_counters(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name, drv in (("motor", self.robot.motor), ("sensor", self.robot.sensors)):
            out[name] = {**drv.client.stats.as_dict(), "reboots_recovered": drv.reboots,
                         "implausible_rejected": drv.implausible,
                         "rejected_uncorrupted": self.true_rejected.get(drv.client.address, 0)}
        return out
