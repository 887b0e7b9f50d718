"""Building an emulated robot for the host's integration tests (tests may import the emulator)."""

from __future__ import annotations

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
    return emu.faults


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
        """Worst (heading deg, position m) error gathered within any ``span_s`` window
        (emulator.experiments.metrics.window_errors)."""
        from emulator.experiments.metrics import Sample as MSample
        from emulator.experiments.metrics import window_errors

        return window_errors([MSample(s.t_s, s.est.x_mm / 1000, s.est.y_mm / 1000,
                                      s.est.heading_rad, *s.truth) for s in self.samples], span_s)
