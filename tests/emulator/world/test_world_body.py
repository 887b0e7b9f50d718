"""Skid-steer body: straight driving, turning in place, slip; arena rays; truth."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest

from emulator.interfaces import BridgeMode
from emulator.plant.drivetrain import Drivetrain
from emulator.plant.hbridge import BridgePair
from emulator.plant.motor import GearMotor
from emulator.plant.wheel import make_wheel
from emulator.world.arena import Arena, Box
from emulator.world.body import SkidSteerBody, lateral_mu_for_track_factor
from emulator.world.truth import PROXIMITY_MOUNTS, EnvironmentParams, WorldTruth

DT = 0.001
NOMINAL_D = 0.114
NOMINAL_TRACK = 0.255
CPR = 5760


class Robot:
    def __init__(self, diameters_mm: Sequence[float] = (114, 114, 114, 114),
                 track_factor: float = 1.6, floor_sigma: float = 0.0, floor_seed: int = 0) -> None:
        rng = np.random.default_rng(0)
        self.wheels = [make_wheel(str(i), d / 1000, GearMotor(), BridgePair(), rng)
                       for i, d in enumerate(diameters_mm)]
        self.dt = Drivetrain(self.wheels)
        self.body = SkidSteerBody(self.wheels, self.dt.positions_m,
                                  mu_y=lateral_mu_for_track_factor(track_factor, 0.8, 0.255, 0.2),
                                  floor_mu_sigma=floor_sigma,
                                  rng=np.random.default_rng(floor_seed))

    def drive(self, duties: Sequence[int], t_s: float) -> None:
        for w, d in zip(self.wheels, duties, strict=True):
            w.set_bridge(BridgeMode.FORWARD if d >= 0 else BridgeMode.REVERSE, abs(d))
        for _ in range(round(t_s / DT)):
            self.dt.update_drive(12.0, DT)
            self.body.step(DT)

    def brake(self, t_s: float) -> None:
        for w in self.wheels:
            w.set_bridge(BridgeMode.BRAKE, 0)
        for _ in range(round(t_s / DT)):
            self.dt.update_drive(12.0, DT)
            self.body.step(DT)

    def counts(self) -> list[int]:
        return [w.encoder_count() for w in self.wheels]


def odometry(c0: list[int], c1: list[int]) -> tuple[float, float]:
    """Distance and heading change the host computes with the nominal 114 mm and 255 mm."""
    d = [(b - a) / CPR * math.pi * NOMINAL_D for a, b in zip(c0, c1, strict=True)]
    left = (d[0] + d[1]) / 2
    right = (d[2] + d[3]) / 2
    return (left + right) / 2, (right - left) / NOMINAL_TRACK


@pytest.mark.parametrize("duty", [200, 500, 900])
def test_equal_wheels_drive_straight_along_x_at_the_wheel_speed(duty: int) -> None:
    r = Robot()
    r.drive([duty] * 4, 2.0)
    v_wheel = sum(w.omega_rad_s * w.radius_m for w in r.wheels) / 4
    assert r.body.vx_m_s == pytest.approx(v_wheel, rel=0.01)
    x, y, h = r.body.pose
    assert x > 0.5 * v_wheel * 2.0
    assert abs(y) < 1e-9 and abs(h) < 1e-9


def test_free_running_top_speed_is_about_0_9_m_s() -> None:
    r = Robot()
    r.drive([1000] * 4, 2.0)
    assert r.body.vx_m_s == pytest.approx(0.9, rel=0.1)


def test_measured_diameters_curve_towards_the_smaller_wheel() -> None:
    # left front 113.3 mm is the smallest: the left side is slower, the robot drifts left
    r = Robot(diameters_mm=(113.3, 114.1, 114.3, 114.3))
    r.drive([400] * 4, 3.0)
    x, y, h = r.body.pose
    assert h > 1e-3 and y > 0.0


@pytest.mark.parametrize("factor", [1.3, 1.6, 2.0])
def test_turn_in_place_rotates_less_than_nominal_odometry(factor: float) -> None:
    r = Robot(track_factor=factor)
    r.drive([-500, -500, 500, 500], 0.5)
    h0, c0 = r.body.heading_rad, r.counts()
    r.drive([-500, -500, 500, 500], 1.0)
    _, odo_turn = odometry(c0, r.counts())
    true_turn = r.body.heading_rad - h0
    assert 0.0 < true_turn < odo_turn
    measured = odo_turn / true_turn
    assert measured == pytest.approx(factor, rel=0.15)
    assert abs(r.body.x_m) < 1e-3 and abs(r.body.y_m) < 1e-3


def _turn_displacement_mm(floor_sigma: float, seed: int) -> float:
    r = Robot(floor_sigma=floor_sigma, floor_seed=seed)
    r.drive([-500, -500, 500, 500], 1.5)
    r.brake(0.5)
    return 1000.0 * math.hypot(r.body.x_m, r.body.y_m)


def test_uneven_floor_friction_moves_the_centre_of_a_turn_in_place() -> None:
    # uniform floor: the centre stays put (test above); 10 % friction variation: it wanders,
    # by a different amount for each floor (seed), the same for the same floor
    moved = [_turn_displacement_mm(0.10, seed) for seed in (0, 1, 2)]
    assert _turn_displacement_mm(0.0, 0) < 0.5
    assert all(0.5 < d < 60.0 for d in moved), moved
    assert len({round(d, 6) for d in moved}) == 3
    assert _turn_displacement_mm(0.10, 1) == moved[1]


def test_uneven_floor_barely_changes_straight_driving() -> None:
    r = Robot(floor_sigma=0.10)
    r.drive([400] * 4, 2.0)
    x, y, h = r.body.pose
    assert abs(h) < 2e-3 and abs(y) < 1e-3, (y, h)


@pytest.mark.parametrize("kwargs", [{"floor_mu_sigma": 0.1}, {"floor_cell_m": 0.0}])
def test_floor_variation_needs_an_rng_and_a_cell(kwargs: dict[str, Any]) -> None:
    r = Robot()
    with pytest.raises(ValueError):
        SkidSteerBody(r.wheels, r.dt.positions_m, **kwargs)


def test_effective_track_factor_orders_with_the_parameter() -> None:
    turns = []
    for factor in (1.3, 1.6, 2.0):
        r = Robot(track_factor=factor)
        r.drive([-500, -500, 500, 500], 1.0)
        turns.append(r.body.heading_rad)
    assert turns[0] > turns[1] > turns[2] > 0


def test_acceleration_and_braking_slip_grow_with_speed() -> None:
    # true wheel rotation (not counts: the slip at low speed is below one count)
    def tread_m(r: Robot) -> float:
        return sum(w.angle_rad * w.radius_m for w in r.wheels) / 4

    accel, brake = [], []
    for duty in (200, 500, 1000):
        r = Robot()
        r.drive([duty] * 4, 1.5)
        t_a, x_a = tread_m(r), r.body.x_m
        r.brake(1.0)
        accel.append(t_a - x_a)                                  # wheels ran ahead
        brake.append((r.body.x_m - x_a) - (tread_m(r) - t_a))    # the body slid on
    assert 0 < accel[0] < accel[1] < accel[2]
    assert 0 < brake[0] < brake[1] < brake[2]


def test_hard_start_spins_the_wheels() -> None:
    r = Robot()
    r.drive([1000] * 4, 0.05)
    tread = sum(w.omega_rad_s * w.radius_m for w in r.wheels) / 4
    assert tread > 1.03 * r.body.vx_m_s


# -- arena ---------------------------------------------------------------------------

WALLS = Box(-2.0, -1.0, 2.0, 1.0)


@pytest.mark.parametrize(
    ("ox", "oy", "angle_deg", "expected"),
    [(0, 0, 0, 2.0), (0, 0, 180, 2.0), (0, 0, 90, 1.0), (0, 0, -90, 1.0),
     (1.0, 0, 0, 1.0), (0, 0, 45, math.sqrt(2)), (1.5, 0.5, 45, math.sqrt(2) * 0.5)],
)
def test_ray_to_walls(ox: float, oy: float, angle_deg: float, expected: float) -> None:
    assert Arena(WALLS).ray_distance_m(ox, oy, math.radians(angle_deg)) == pytest.approx(expected)


@pytest.mark.parametrize(
    ("angle_deg", "expected"),
    [(0, 0.5), (10, 0.5 / math.cos(math.radians(10))), (90, 1.0), (180, 2.0)],
)
def test_ray_hits_a_box_before_the_wall(angle_deg: float, expected: float) -> None:
    arena = Arena(WALLS, [Box(0.5, -0.2, 0.7, 0.2)])
    assert arena.ray_distance_m(0, 0, math.radians(angle_deg)) == pytest.approx(expected)


def test_open_floor_sees_nothing() -> None:
    assert Arena(None).ray_distance_m(0, 0, 0.3) == math.inf


# -- truth ------------------------------------------------------------------------

def make_truth(pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
               environment: EnvironmentParams | None = None) -> WorldTruth:
    r = Robot()
    r.body.x_m, r.body.y_m, r.body.heading_rad = pose
    return WorldTruth(r.body, Arena(Box(-2, -2, 2, 2)), environment)


def test_truth_at_rest() -> None:
    t = make_truth()
    assert t.specific_force_mps2() == pytest.approx((0.0, 0.0, 9.80665))
    assert t.angular_rate_rad_s() == (0.0, 0.0, 0.0)
    assert t.pose == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("heading_deg", [0, 90, 180, -45])
def test_magnetic_field_turns_with_the_heading(heading_deg: float) -> None:
    t = make_truth((0, 0, math.radians(heading_deg)),
                   EnvironmentParams(magnetic_field_gauss=0.5, magnetic_inclination_deg=60))
    bx, by, bz = t.magnetic_field_gauss()
    h = 0.5 * math.cos(math.radians(60))
    assert bx == pytest.approx(h * math.cos(math.radians(-heading_deg)), abs=1e-12)
    assert by == pytest.approx(h * math.sin(math.radians(-heading_deg)), abs=1e-12)
    assert bz == pytest.approx(-0.5 * math.sin(math.radians(60)))


@pytest.mark.parametrize(
    ("index", "expected_m"),
    [(1, 2.0 - 0.16), (2, 2.0 - 0.16), (4, 2.0 - 0.155), (5, 2.0 - 0.155), (7, 2.0 - 0.16),
     (8, 2.0 - 0.16), (10, 2.0 - 0.155), (11, 2.0 - 0.155)],
)
def test_proximity_sensors_face_their_walls_in_protocol_order(index: int, expected_m: float) -> None:
    d, angle = make_truth().proximity_target(index)
    assert d == pytest.approx(expected_m)
    assert angle == 0.0


def test_proximity_mounts_are_in_protocol_order() -> None:
    m = PROXIMITY_MOUNTS
    assert len(m) == 12
    assert [p.y_m for p in m[0:4]] == sorted((p.y_m for p in m[0:4]), reverse=True)  # front L->R
    assert m[4].x_m > m[5].x_m and m[4].y_m < 0                                     # right F->R
    assert [p.y_m for p in m[6:10]] == sorted(p.y_m for p in m[6:10])                # rear R->L
    assert m[10].x_m < m[11].x_m and m[10].y_m > 0                                  # left R->F


def test_proximity_sees_a_box_and_the_sharp_detectors_see_ahead() -> None:
    r = Robot()
    t = WorldTruth(r.body, Arena(Box(-2, -2, 2, 2), [Box(0.3, -0.5, 0.4, 0.5)]))
    assert t.proximity_target(1)[0] == pytest.approx(0.14)
    assert t.digital_proximity(0) == pytest.approx(0.14)
    assert t.digital_proximity(1) == pytest.approx(0.14)


def _state(r: Robot) -> tuple[float, ...]:
    b = r.body
    out = [b.x_m, b.y_m, b.heading_rad, b.vx_m_s, b.vy_m_s, b.yaw_rate_rad_s, b.ax_mps2, b.ay_mps2]
    for w in r.wheels:
        out += [w.omega_rad_s, w.angle_rad, w.torque_nm]
    return tuple(out)


def test_a_robot_at_rest_stays_exactly_at_rest_and_the_skipped_step_is_exact() -> None:
    """At rest and undriven the step skips the contact loop; its floats must be the loop's."""
    r = Robot(floor_sigma=0.1)
    r.body.x_m, r.body.y_m, r.body.heading_rad = -1.25, 0.5, 2.0
    before = _state(r)
    for _ in range(200):
        r.dt.update_drive(12.0, DT)
        r.body.step(DT)
    after = _state(r)
    assert after[:3] == before[:3]
    assert all(math.copysign(1.0, v) == 1.0 for v in after[3:] if v == 0.0)  # no -0.0 appears
    # what the full contact loop gives from this state: no force, nothing turns
    twin = Robot(floor_sigma=0.1)
    assert twin.body._contact_forces(DT, 0.0, 0.0, 0.0) == (0.0, 0.0, 0.0)
    assert _state(twin) == _state(Robot(floor_sigma=0.1))


def test_a_robot_at_rest_moves_as_soon_as_its_bridges_drive() -> None:
    r = Robot()
    r.drive([0] * 4, 0.05)  # undriven: at rest, the bridges' undervoltage lockout released
    assert _state(r)[3:6] == (0.0, 0.0, 0.0)
    r.drive([500] * 4, DT)
    assert all(w.omega_rad_s > 0.0 for w in r.wheels)
    r.drive([500] * 4, 0.2)
    assert r.body.x_m > 0.0
