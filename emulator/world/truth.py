"""Ground truth for the sensor chips (implements emulator.interfaces.Truth).

Mounting of the proximity sensors (A: the thesis gives the boards, not coordinates),
in protocol order (protocol-v1.md section 6): 0-3 front, left to right; 4-5 right side,
front to rear; 6-9 rear, right to left; 10-11 left side, rear to front. The outer front
and rear sensors look 20 degrees outwards. The two Sharp GP2Y0D340K detectors sit on
the front board, 0 left, 1 right, looking straight ahead. All IMU chips are at the
geometric centre, axes aligned with the body frame (hardware.md section 1).

Earth's field (A: northern Poland, where the robot was built): 0.50 gauss total,
inclination 68 degrees down; the arena's x axis points ``magnetic_azimuth_deg`` east of
magnetic north.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from emulator.interfaces import Truth
from emulator.world.arena import Arena, Box, ray_distances
from emulator.world.body import SkidSteerBody


@dataclass(frozen=True, slots=True)
class Mount:
    """A sensor's position (m) and axis direction (rad from +x, CCW) in the body frame."""

    x_m: float
    y_m: float
    axis_rad: float


_D = math.radians
PROXIMITY_MOUNTS: tuple[Mount, ...] = (
    Mount(0.160, 0.090, _D(20)),     # 0 front left
    Mount(0.160, 0.030, 0.0),        # 1
    Mount(0.160, -0.030, 0.0),       # 2
    Mount(0.160, -0.090, _D(-20)),   # 3 front right
    Mount(0.030, -0.155, _D(-90)),   # 4 right side, front
    Mount(-0.030, -0.155, _D(-90)),  # 5 right side, rear
    Mount(-0.160, -0.090, _D(-160)),  # 6 rear right
    Mount(-0.160, -0.030, _D(180)),  # 7
    Mount(-0.160, 0.030, _D(180)),   # 8
    Mount(-0.160, 0.090, _D(160)),   # 9 rear left
    Mount(-0.030, 0.155, _D(90)),    # 10 left side, rear
    Mount(0.030, 0.155, _D(90)),     # 11 left side, front
)
SHARP_MOUNTS: tuple[Mount, ...] = (
    Mount(0.160, 0.060, 0.0),        # 0 left
    Mount(0.160, -0.060, 0.0),       # 1 right
)
# The VCNL4020's emitter/detector cone: rays every 10 degrees within +-50 degrees, the
# published response cos(1.24 theta) / d^2 reaching zero at 72 degrees (hardware.md sec 4).
PROXIMITY_RAY_ANGLES_RAD = tuple(_D(a) for a in range(-50, 51, 10))
PROXIMITY_ANGLE_GAIN = 1.24
# (offset, cos(gain * offset)) per ray
_PROXIMITY_RAYS = tuple((off, math.cos(PROXIMITY_ANGLE_GAIN * off)) for off in PROXIMITY_RAY_ANGLES_RAD)

# (x_m, y_m, heading_rad, walls, boxes): the inputs of one proximity measurement
ProximitySnapshot = tuple[float, float, float, Box | None, tuple[Box, ...]]


def _mount_at(m: Mount, x_m: float, y_m: float, heading_rad: float) -> tuple[float, float, float]:
    """A mount's world position and axis for the body pose (x_m, y_m, heading_rad)."""
    c = math.cos(heading_rad)
    s = math.sin(heading_rad)
    return (x_m + m.x_m * c - m.y_m * s, y_m + m.x_m * s + m.y_m * c, heading_rad + m.axis_rad)


FIELD_TOTAL_GAUSS = 0.50     # (A)
FIELD_INCLINATION_DEG = 68.0  # (A)
AMBIENT_C = 22.0             # (A)


class WorldTruth(Truth):
    def __init__(
        self,
        body: SkidSteerBody,
        arena: Arena,
        *,
        field_total_gauss: float = FIELD_TOTAL_GAUSS,
        field_inclination_deg: float = FIELD_INCLINATION_DEG,
        magnetic_azimuth_deg: float = 0.0,
        board_temperature_c: float = AMBIENT_C,
        probe_temperature_c: float = AMBIENT_C,
        proximity_mounts: tuple[Mount, ...] = PROXIMITY_MOUNTS,
        sharp_mounts: tuple[Mount, ...] = SHARP_MOUNTS,
    ) -> None:
        self.body = body
        self.arena = arena
        inc = math.radians(field_inclination_deg)
        self.field_horizontal_gauss = field_total_gauss * math.cos(inc)
        self.field_down_gauss = field_total_gauss * math.sin(inc)
        self.magnetic_azimuth_rad = math.radians(magnetic_azimuth_deg)
        self.board_temperature = board_temperature_c
        self.probe_temperature = probe_temperature_c
        self.proximity_mounts = proximity_mounts
        self.sharp_mounts = sharp_mounts

    # -- pose ------------------------------------------------------------------------
    @property
    def pose(self) -> tuple[float, float, float]:
        """(x_m, y_m, heading_rad) in the arena frame; heading is not wrapped."""
        b = self.body
        return (b.x_m, b.y_m, b.heading_rad)

    @property
    def velocity_m_s(self) -> tuple[float, float]:
        """Body-frame (forward, left) velocity."""
        return (self.body.vx_m_s, self.body.vy_m_s)

    # -- Truth protocol ------------------------------------------------------------
    def specific_force_mps2(self) -> tuple[float, float, float]:
        b = self.body
        return (b.ax_mps2, b.ay_mps2, b.gravity_mps2)

    def angular_rate_rad_s(self) -> tuple[float, float, float]:
        return (0.0, 0.0, self.body.yaw_rate_rad_s)

    def magnetic_field_gauss(self) -> tuple[float, float, float]:
        # north lies magnetic_azimuth CCW from the arena's +x seen from above
        a = self.magnetic_azimuth_rad - self.body.heading_rad
        h = self.field_horizontal_gauss
        return (h * math.cos(a), h * math.sin(a), -self.field_down_gauss)

    def temperature_c(self) -> float:
        return self.board_temperature

    def probe_temperature_c(self) -> float:
        return self.probe_temperature

    def _mount_world(self, m: Mount) -> tuple[float, float, float]:
        b = self.body
        return _mount_at(m, b.x_m, b.y_m, b.heading_rad)

    def proximity_target(self, sensor_index: int) -> tuple[float, float]:
        b = self.body
        walls, boxes = self.arena.surfaces()
        return self.proximity_target_from(sensor_index, (b.x_m, b.y_m, b.heading_rad, walls, boxes))

    def proximity_snapshot(self) -> ProximitySnapshot:
        """What ``proximity_target`` depends on, now: the pose and the arena's surfaces
        (a deferred proximity measurement is computed from it later, the same numbers)."""
        b = self.body
        walls, boxes = self.arena.surfaces()
        return (b.x_m, b.y_m, b.heading_rad, walls, boxes)

    def proximity_target_from(self, sensor_index: int, snap: ProximitySnapshot) -> tuple[float, float]:
        """``proximity_target`` as it was when ``snap`` was taken."""
        x, y, heading, walls, boxes = snap
        ox, oy, axis = _mount_at(self.proximity_mounts[sensor_index], x, y, heading)
        best_d = math.inf
        best_a = 0.0
        best_score = 0.0
        inf = math.inf
        # the sweep calls this ~270 times a second: all rays in one arena call, and the
        # cone's angular weights are constants
        dists = ray_distances(walls, boxes, ox, oy, [axis + off for off in PROXIMITY_RAY_ANGLES_RAD])
        for (off, weight), d in zip(_PROXIMITY_RAYS, dists, strict=True):
            if d == inf:
                continue
            # brightest return wins: the sensor's response is cos(1.24 theta) / d^2
            # (d floored at 1 mm as max(d, 1e-3) would, without a call per ray)
            score = weight / (1e-3 if d < 1e-3 else d) ** 2
            if score > best_score:
                best_score, best_d, best_a = score, d, off
        return (best_d, best_a)

    def digital_proximity(self, index: int) -> float:
        ox, oy, axis = self._mount_world(self.sharp_mounts[index])
        return self.arena.ray_distance_m(ox, oy, axis)
