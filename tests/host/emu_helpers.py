"""Building an emulated robot for the host's integration tests (tests may import the emulator)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import pytest

from host.gpio import adapt_power_switches
from host.localization import Pose
from host.motion import TickRecord
from host.robot import Robot

NEEDED_MODULES = ("motor_controller", "sensor_module")


def make_emulator(seed: int = 1) -> Any:
    emu_mod = pytest.importorskip("emulator.emulator", reason="emulator.Emulator not built yet")
    emu = emu_mod.Emulator(seed=seed)
    missing = [m for m in NEEDED_MODULES if m not in getattr(emu, "modules", {})]
    if missing:
        pytest.skip(f"emulator lacks firmware model(s): {', '.join(missing)}")
    return emu


def make_faults(emu: Any) -> Any:
    if getattr(emu, "faults", None) is not None:
        return emu.faults
    faults_mod = pytest.importorskip("emulator.faults", reason="emulator fault injection not built")
    modules = {"motor": emu.modules["motor_controller"], "sensor": emu.modules["sensor_module"]}
    return faults_mod.Faults(emu.clock, emu.i2c, emu.rng("host-test-faults"), modules=modules)


def make_robot(emu: Any, **kwargs: Any) -> Robot:
    return Robot(emu.bus, emu.clock, adapt_power_switches(emu.gpio), **kwargs)


@dataclass
class Sample:
    t_s: float
    est: Pose
    truth: tuple[float, float, float]  # x_m, y_m, heading_rad


class TruthRecorder:
    """on_tick hook: estimate and truth side by side every ``every_s``."""

    def __init__(self, emu: Any, every_s: float = 0.1) -> None:
        self.emu = emu
        self.every_s = every_s
        self.samples: list[Sample] = []

    def __call__(self, tr: TickRecord) -> None:
        if not self.samples or tr.t_s - self.samples[-1].t_s >= self.every_s - 1e-9:
            self.samples.append(Sample(tr.t_s, tr.pose, tuple(self.emu.truth.pose)))  # type: ignore[arg-type]

    def window_errors(self, span_s: float = 10.0) -> tuple[float, float]:
        """Worst (heading deg, position m) error that builds up within any ``span_s`` window:
        the estimate's motion from the window's start, against the truth's, each in its own
        start frame (as if the estimate had been reset to the truth at the window's start)."""
        worst_h = worst_p = 0.0
        s = self.samples
        for i, a in enumerate(s):
            for b in s[i + 1:]:
                if b.t_s - a.t_s > span_s + 1e-9:
                    break
                de = _local((b.est.x_mm - a.est.x_mm) / 1000, (b.est.y_mm - a.est.y_mm) / 1000,
                            a.est.heading_rad)
                dt = _local(b.truth[0] - a.truth[0], b.truth[1] - a.truth[1], a.truth[2])
                worst_p = max(worst_p, math.hypot(de[0] - dt[0], de[1] - dt[1]))
                dh = (b.est.heading_rad - a.est.heading_rad) - (b.truth[2] - a.truth[2])
                worst_h = max(worst_h, abs(math.degrees(math.remainder(dh, 2 * math.pi))))
        return worst_h, worst_p


def _local(dx: float, dy: float, heading: float) -> tuple[float, float]:
    c, s = math.cos(heading), math.sin(heading)
    return c * dx + s * dy, -s * dx + c * dy
