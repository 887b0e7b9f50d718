"""A kinematic fake robot for the executor's unit tests: no emulator, no bus."""

from __future__ import annotations

import math
from collections.abc import Sequence

from host.errors import LinkError
from host.motion.interfaces import EncoderReading, ImuReading
from host.robot_constants import MM_PER_COUNT, TRACK_MM


class FakeRobot:
    """Skid-steer kinematics: wheel speeds follow commands with a first-order lag; the body
    turns with an effective track ``skid`` times the geometric one, as a skid-steer robot does;
    the gyro reads ``gyro_scale`` times the true rate."""

    def __init__(self, skid: float = 1.5, gyro_scale: float = 1.0 / 1.04, tau_s: float = 0.05,
                 step_s: float = 0.001) -> None:
        self.t = 0.0
        self.skid = skid
        self.gyro_scale = gyro_scale
        self.tau_s = tau_s
        self.step_s = step_s
        self.cmd = [0.0] * 4
        self.v = [0.0] * 4
        self.pos_mm = [0.0] * 4
        self.x_mm = self.y_mm = self.heading_rad = 0.0
        self.rate_rad_s = 0.0
        self.mode = "coast"
        self.calls: list[str] = []
        self.fail_reads = 0  # the next n sensor reads raise LinkError
        self.epoch = 0  # the controller's boot count, as the motor driver reports it
        self.sent: list[tuple[float, tuple[int, ...]]] = []  # every SET_SPEED: (t, speeds)

    # clock seam
    def now(self) -> float:
        return self.t

    def sleep(self, dt_s: float) -> None:
        assert dt_s >= 0
        t_end = self.t + dt_s
        while self.t < t_end - 1e-12:
            h = min(self.step_s, t_end - self.t)
            self._integrate(h)
            self.t += h

    def _integrate(self, h: float) -> None:
        for i in range(4):
            target = 0.0 if self.mode in ("coast", "brake") else self.cmd[i]
            self.v[i] += (target - self.v[i]) * min(1.0, h / self.tau_s)
            self.pos_mm[i] += self.v[i] * h
        vl = (self.v[0] + self.v[1]) / 2
        vr = (self.v[2] + self.v[3]) / 2
        self.rate_rad_s = (vr - vl) / (TRACK_MM * self.skid)
        vc = (vl + vr) / 2
        self.x_mm += vc * math.cos(self.heading_rad) * h
        self.y_mm += vc * math.sin(self.heading_rad) * h
        self.heading_rad += self.rate_rad_s * h

    # drive
    def set_speed(self, speeds_mm_s: Sequence[int]) -> None:
        self.cmd = [float(s) for s in speeds_mm_s]
        self.mode = "speed"
        self.sent.append((self.t, tuple(speeds_mm_s)))

    def coast(self) -> None:
        self.mode = "coast"
        self.calls.append("coast")

    def brake(self) -> None:
        self.mode = "brake"
        self.calls.append("brake")

    def read_encoders(self) -> EncoderReading:
        if self.fail_reads:
            self.fail_reads -= 1
            raise LinkError("fake: no answer")
        c = tuple(int(round(p / MM_PER_COUNT)) for p in self.pos_mm)
        return EncoderReading((c[0], c[1], c[2], c[3]), int(self.t * 1000), self.epoch)

    # imu
    def read_imu(self) -> ImuReading:
        return ImuReading((0.0, 0.0, self.rate_rad_s * self.gyro_scale), (0.0, 0.0, 1.0))
