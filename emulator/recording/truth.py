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
    TRUTH_PACKING,
    TRUTH_POSE_TOPIC,
    WHEELS_TOPIC,
    WORLD_FRAME,
)

__all__ = ["DEFAULT_RATE_HZ", "POWER_TOPIC", "ROBOT_FRAME", "TF_STATIC_TOPIC", "TF_TOPIC",
           "TRUTH_BODY_TOPIC", "TRUTH_POSE_TOPIC", "TruthSampler", "WHEELS_TOPIC", "WORLD_FRAME"]

IMU_UNITS: Final = 2  # the sensor module's two IMU units; the model puts both at the body origin
STATIC_EVERY_S: Final = 1.0
DEFAULT_RATE_HZ: Final = 25.0  # truth for plots and the 3D view; the host estimate has every tick
_pack: Final = TRUTH_PACKING.pack


class TruthSampler:
    """Samples ``emu`` every ``1 / rate_hz`` s of virtual time into ``feed``."""

    def __init__(self, feed: Feed, emu: Emulator, *, rate_hz: float = DEFAULT_RATE_HZ,
                 before_log: Callable[[int], None] | None = None) -> None:
        if not rate_hz > 0:
            raise ValueError(f"truth sample rate must be positive, got {rate_hz!r} Hz")
        self.feed, self.emu, self.before_log = feed, emu, before_log
        self.period_s = 1.0 / rate_hz
        r = emu.scenario.robot
        # each wheel's lateral offset, m (its ground speed: the body's vx less yaw rate x it)
        self._lateral_m: list[float] = [
            py for _px, py in wheel_positions_m(r.track_mm / 1000.0, r.wheelbase_mm / 1000.0)]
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
        feed.truth(t, self._packed())
        self.samples += 1
        if feed.live:  # a live viewer: everything so far goes out now
            feed.flush()

    def _packed(self) -> bytes:
        """The sample now, packed (``samples.TRUTH_PACKING``) in one call; typed locals and
        plain indexing, so the compiled build reads the models' fields directly."""
        emu = self.emu
        x, y, h = emu.truth.pose
        body = emu.body
        vx = body.vx_m_s
        yaw_rate = body.yaw_rate_rad_s
        w0, w1, w2, w3 = emu.wheels  # WHEEL_NAMES order
        g0, g1, g2, g3 = [(vx - yaw_rate * lat) * 1000.0 for lat in self._lateral_m]  # ground
        b0, b1, b2, b3 = w0.bridge, w1.bridge, w2.bridge, w3.bridge
        p = emu.power
        b = p.battery
        rails = 0
        bit = 1
        for on in p.rail_on.values():  # SWITCH_NAMES order, as made
            if on:
                rails |= bit
            bit <<= 1
        return _pack(
            x, y, h, vx, body.vy_m_s, yaw_rate,
            w0.speed_mm_s, g0, w0.current_a, b0.duty, b0.mode, b0.tj_c, w0.alert,
            w1.speed_mm_s, g1, w1.current_a, b1.duty, b1.mode, b1.tj_c, w1.alert,
            w2.speed_mm_s, g2, w2.current_a, b2.duty, b2.mode, b2.tj_c, w2.alert,
            w3.speed_mm_s, g3, w3.current_a, b3.duty, b3.mode, b3.tj_c, w3.alert,
            b.terminal_v, b.ocv_v, b.soc, b.current_a, p.motor_line_v, p.logic_line_v,
            p.cutoff.on, p.cutoff.transitions, rails)

    def _static(self) -> list[Transform]:
        truth = self.emu.truth
        out: list[Transform] = [(ROBOT_FRAME, f"imu{u}", 0.0, 0.0, 0.0) for u in range(IMU_UNITS)]
        for i, m in enumerate(truth.proximity_mounts):
            out.append((ROBOT_FRAME, f"proximity{i}", m.x_m, m.y_m, m.axis_rad))
        for i, m in enumerate(truth.sharp_mounts):
            out.append((ROBOT_FRAME, f"sharp{i}", m.x_m, m.y_m, m.axis_rad))
        return out
