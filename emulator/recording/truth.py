"""What the emulator knows and the host cannot see, sampled at a fixed virtual rate.

A clock event (it only reads state, so the run is the same with or without it)
logs the true pose, the transform tree, the drive train (rim and ground speed,
slip, current, duty, bridge temperature) and the power system (pack, cutoff,
rails). The static part of the tree (the sensors in the robot frame) is
repeated once a second, so a live viewer that joins late still gets it. With a
live server, each sample also flushes the feed, so the viewer is at most one
sample period behind.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Final

from emulator.emulator import Emulator
from emulator.plant.drivetrain import wheel_positions_m
from emulator.recording import schemas
from emulator.recording.feed import Feed, Transform
from emulator.recording.samples import (
    POWER_TOPIC,
    ROBOT_FRAME,
    TF_STATIC_TOPIC,
    TF_TOPIC,
    TRUTH_BODY_TOPIC,
    TRUTH_POSE_TOPIC,
    WHEELS_TOPIC,
    WORLD_FRAME,
    PowerSample,
    WheelSample,
)

__all__ = ["DEFAULT_RATE_HZ", "POWER_TOPIC", "ROBOT_FRAME", "TF_STATIC_TOPIC", "TF_TOPIC",
           "TRUTH_BODY_TOPIC", "TRUTH_POSE_TOPIC", "TruthSampler", "WHEELS_TOPIC", "WORLD_FRAME"]

IMU_UNITS: Final = 2  # the sensor module's two IMU units; the model puts both at the body origin
STATIC_EVERY_S: Final = 1.0
DEFAULT_RATE_HZ: Final = 25.0  # truth for plots and the 3D view; the host estimate has every tick


class TruthSampler:
    """Samples ``emu`` every ``1 / rate_hz`` s of virtual time into ``feed``."""

    def __init__(self, feed: Feed, emu: Emulator, *, rate_hz: float = DEFAULT_RATE_HZ,
                 before_log: Callable[[int], None] | None = None) -> None:
        if not rate_hz > 0:
            raise ValueError(f"truth sample rate must be positive, got {rate_hz!r} Hz")
        self.feed, self.emu, self.before_log = feed, emu, before_log
        self.period_s = 1.0 / rate_hz
        r = emu.scenario.robot
        self._positions = wheel_positions_m(r.track_mm / 1000.0, r.wheelbase_mm / 1000.0)
        self._static_next_ns = 0
        feed.foxglove_channel(TRUTH_POSE_TOPIC, "PoseInFrame")
        feed.foxglove_channel(TF_TOPIC, "FrameTransforms")
        feed.foxglove_channel(TF_STATIC_TOPIC, "FrameTransforms")
        feed.json_channel(TRUTH_BODY_TOPIC, schemas.BODY)
        feed.json_channel(WHEELS_TOPIC, schemas.WHEELS)
        feed.json_channel(POWER_TOPIC, schemas.POWER)
        self.event = emu.clock.schedule_every(self.period_s, self.sample, start_s=emu.clock.now())
        self.samples = 0

    def close(self) -> None:
        self.event.cancel()

    def sample(self) -> None:
        emu, feed = self.emu, self.feed
        t = emu.clock.now_ns()
        if self.before_log is not None:
            self.before_log(t)
        if t >= self._static_next_ns:
            feed.transforms(TF_STATIC_TOPIC, t, self._static())
            self._static_next_ns = t + round(STATIC_EVERY_S * 1e9)
        x, y, h = emu.truth.pose
        body = emu.body
        # float(): a pure build's numpy scalars as plain floats, for the worker's pipe
        feed.truth(t, ((float(x), float(y), float(h)),
                       (float(body.vx_m_s), float(body.vy_m_s), float(body.yaw_rate_rad_s)),
                       self._wheels(), self._power()))
        self.samples += 1
        if feed.live:  # a live viewer: everything so far goes out now
            feed.flush()

    def _static(self) -> list[Transform]:
        truth = self.emu.truth
        out: list[Transform] = [(ROBOT_FRAME, f"imu{u}", 0.0, 0.0, 0.0) for u in range(IMU_UNITS)]
        for i, m in enumerate(truth.proximity_mounts):
            out.append((ROBOT_FRAME, f"proximity{i}", m.x_m, m.y_m, m.axis_rad))
        for i, m in enumerate(truth.sharp_mounts):
            out.append((ROBOT_FRAME, f"sharp{i}", m.x_m, m.y_m, m.axis_rad))
        return out

    def _wheels(self) -> list[WheelSample]:
        body = self.emu.body
        vx, yaw_rate = body.vx_m_s, body.yaw_rate_rad_s
        out: list[WheelSample] = []
        for w, (_px, py) in zip(self.emu.wheels, self._positions, strict=True):
            bridge = w.bridge
            out.append((float(w.speed_mm_s), float((vx - yaw_rate * py) * 1000.0),
                        float(w.current_a), float(bridge.duty), int(bridge.mode),
                        float(bridge.tj_c), bool(w.alert)))
        return out

    def _power(self) -> PowerSample:
        p = self.emu.power
        b = p.battery
        return (float(b.terminal_v), float(b.ocv_v), float(b.soc), float(b.current_a),
                float(p.motor_line_v), float(p.logic_line_v), bool(p.cutoff.on),
                int(p.cutoff.transitions), dict(p.rail_on))
