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

import math
from collections.abc import Callable
from typing import Any, Final

from emulator.emulator import Emulator
from emulator.interfaces import BridgeMode
from emulator.plant.drivetrain import WHEEL_NAMES, wheel_positions_m
from emulator.recording import schemas
from emulator.recording.feed import Feed, Transform

TRUTH_POSE_TOPIC: Final = "/truth/pose"
TRUTH_BODY_TOPIC: Final = "/truth/body"
TF_TOPIC: Final = "/tf"
TF_STATIC_TOPIC: Final = "/tf_static"
WHEELS_TOPIC: Final = "/truth/wheels"
POWER_TOPIC: Final = "/truth/power"
WORLD_FRAME: Final = "world"
ROBOT_FRAME: Final = "robot"
IMU_UNITS: Final = 2  # the sensor module's two IMU units; the model puts both at the body origin
STATIC_EVERY_S: Final = 1.0
# by value: an enum member's ``name`` runs Python code, four times a sample
_MODE_NAMES: Final = {int(m): m.name for m in BridgeMode}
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
        x, y, h = (float(v) for v in emu.truth.pose)
        feed.pose(TRUTH_POSE_TOPIC, t, WORLD_FRAME, x, y, h)
        feed.transforms(TF_TOPIC, t, [(WORLD_FRAME, ROBOT_FRAME, x, y, h)])
        if t >= self._static_next_ns:
            feed.transforms(TF_STATIC_TOPIC, t, self._static())
            self._static_next_ns = t + round(STATIC_EVERY_S * 1e9)
        body = emu.body
        feed.log(TRUTH_BODY_TOPIC, {
            "x_m": x, "y_m": y, "heading_deg": math.degrees(h),
            "vx_m_s": body.vx_m_s, "vy_m_s": body.vy_m_s,
            "yaw_rate_dps": math.degrees(body.yaw_rate_rad_s)}, t)
        feed.log(WHEELS_TOPIC, self._wheels(), t)
        feed.log(POWER_TOPIC, self._power(), t)
        self.samples += 1
        if feed.port is not None:  # a live viewer: everything so far goes out now
            feed.flush()

    def _static(self) -> list[Transform]:
        truth = self.emu.truth
        out: list[Transform] = [(ROBOT_FRAME, f"imu{u}", 0.0, 0.0, 0.0) for u in range(IMU_UNITS)]
        for i, m in enumerate(truth.proximity_mounts):
            out.append((ROBOT_FRAME, f"proximity{i}", m.x_m, m.y_m, m.axis_rad))
        for i, m in enumerate(truth.sharp_mounts):
            out.append((ROBOT_FRAME, f"sharp{i}", m.x_m, m.y_m, m.axis_rad))
        return out

    def _wheels(self) -> dict[str, Any]:
        body = self.emu.body
        rim, ground, slip, cur, duty, mode, temp, alert = [], [], [], [], [], [], [], []
        for w, (_px, py) in zip(self.emu.wheels, self._positions, strict=True):
            u = w.speed_mm_s
            g = (body.vx_m_s - body.yaw_rate_rad_s * py) * 1000.0
            rim.append(u)
            ground.append(g)
            slip.append(u - g)
            cur.append(w.current_a)
            duty.append(w.bridge.duty)
            mode.append(_MODE_NAMES[int(w.bridge.mode)])
            temp.append(w.bridge.tj_c)
            alert.append(bool(w.alert))
        return {"names": list(WHEEL_NAMES), "rim_speed_mm_s": rim, "ground_speed_mm_s": ground,
                "slip_mm_s": slip, "current_a": cur, "duty": duty, "bridge_mode": mode,
                "bridge_temperature_c": temp, "bridge_alert": alert}

    def _power(self) -> dict[str, Any]:
        p = self.emu.power
        b = p.battery
        return {"pack_v": b.terminal_v, "ocv_v": b.ocv_v, "soc": b.soc,
                "battery_current_a": b.current_a, "motor_line_v": p.motor_line_v,
                "logic_line_v": p.logic_line_v, "cutoff_on": bool(p.cutoff.on),
                "cutoff_transitions": p.cutoff.transitions, "rails": dict(p.rail_on)}
