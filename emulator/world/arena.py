"""The arena: a rectangle of walls and optional axis-aligned box obstacles, for ray distances.

The robot does not collide with them (A): the body passes through walls; only the
proximity sensors see them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from emulator.params import ParamError, param

INF = math.inf


@dataclass(frozen=True, slots=True)
class Box:
    """Axis-aligned rectangle in world coordinates (m)."""

    x_min: float
    y_min: float
    x_max: float
    y_max: float


def _ray_box(ox: float, oy: float, dx: float, dy: float, b: Box) -> float:
    """Distance along the ray to the box's boundary from outside (slab method), inf if none."""
    tmin = -INF
    tmax = INF
    if dx != 0.0:
        t1 = (b.x_min - ox) / dx
        t2 = (b.x_max - ox) / dx
        if t1 > t2:
            t1, t2 = t2, t1
        tmin, tmax = t1, t2
    elif not b.x_min <= ox <= b.x_max:
        return INF
    if dy != 0.0:
        t1 = (b.y_min - oy) / dy
        t2 = (b.y_max - oy) / dy
        if t1 > t2:
            t1, t2 = t2, t1
        # max()/min() as comparisons: eleven rays per proximity reading cross every box
        if t1 > tmin:
            tmin = t1
        if t2 < tmax:
            tmax = t2
    elif not b.y_min <= oy <= b.y_max:
        return INF
    if tmax < tmin or tmax < 0.0:
        return INF
    return tmin if tmin >= 0.0 else 0.0


class Arena:
    def __init__(self, walls: Box | None, boxes: Sequence[Box] = ()) -> None:
        self.walls = walls
        self.boxes = tuple(boxes)

    @classmethod
    def from_params(cls, p: ArenaParams) -> Arena:
        walls = Box(p.x_min_m, p.y_min_m, p.x_max_m, p.y_max_m) if p.walls else None
        return cls(walls, [Box(b.x_min_m, b.y_min_m, b.x_max_m, b.y_max_m) for b in p.boxes])

    def ray_distance_m(self, ox: float, oy: float, angle_rad: float) -> float:
        """Distance from (ox, oy) along world angle ``angle_rad`` to the first surface."""
        return self.ray_distances_m(ox, oy, (angle_rad,))[0]

    def ray_distances_m(self, ox: float, oy: float, angles_rad: Sequence[float]) -> list[float]:
        """``ray_distance_m`` for each of ``angles_rad`` from the same origin, in one call.

        A proximity reading casts eleven rays and the sweep reads ~270 a second:
        one call for all of them keeps the per-ray cost to the geometry itself.
        """
        return ray_distances(self.walls, self.boxes, ox, oy, angles_rad)

    def surfaces(self) -> tuple[Box | None, tuple[Box, ...]]:
        """The walls and boxes as they are now (what a deferred ray query is computed against)."""
        return self.walls, self.boxes


def ray_distances(walls: Box | None, boxes: tuple[Box, ...], ox: float, oy: float,
                  angles_rad: Sequence[float]) -> list[float]:
    """``Arena.ray_distances_m`` against the given surfaces."""
    w = walls
    cos = math.cos
    sin = math.sin
    out = []
    for angle_rad in angles_rad:
        dx = cos(angle_rad)
        dy = sin(angle_rad)
        best = INF
        if w is not None:
            # from inside the walls the ray leaves through the nearest wall it points at
            # (comparisons, not min(): the same result without a call per wall)
            if dx > 0.0:
                best = (w.x_max - ox) / dx
            elif dx < 0.0:
                best = (w.x_min - ox) / dx
            if dy > 0.0:
                d = (w.y_max - oy) / dy
                if d < best:
                    best = d
            elif dy < 0.0:
                d = (w.y_min - oy) / dy
                if d < best:
                    best = d
            if best < 0.0:
                best = 0.0
        for b in boxes:
            d = _ray_box(ox, oy, dx, dy, b)
            if d < best:
                best = d
        out.append(best)
    return out


def _check_extent(r: Any) -> None:
    """A rectangle (a box, the walls) needs its max above its min on both axes."""
    if not r.x_max_m > r.x_min_m:
        raise ParamError("x_max_m", "must be greater than x_min_m")
    if not r.y_max_m > r.y_min_m:
        raise ParamError("y_max_m", "must be greater than y_min_m")


@dataclass
class BoxParams:
    """An axis-aligned box obstacle."""

    x_min_m: float = param(0.0, unit="m", doc="")
    y_min_m: float = param(0.0, unit="m", doc="")
    x_max_m: float = param(0.1, unit="m", doc="")
    y_max_m: float = param(0.1, unit="m", doc="")

    def check(self) -> None:
        _check_extent(self)


@dataclass
class ArenaParams:
    """Rectangular walls (the robot starts inside) and box obstacles."""

    walls: bool = param(True, doc="false: open floor, no walls")
    x_min_m: float = param(-2.0, unit="m", doc="wall at x = x_min_m")
    x_max_m: float = param(2.0, unit="m", doc="wall at x = x_max_m")
    y_min_m: float = param(-2.0, unit="m", doc="wall at y = y_min_m")
    y_max_m: float = param(2.0, unit="m", doc="wall at y = y_max_m")
    boxes: list[BoxParams] = param([], item=BoxParams, doc="obstacles, as [[arena.boxes]] tables")

    def check(self) -> None:
        _check_extent(self)
