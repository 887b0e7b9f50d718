"""The truth's and the host estimate's samples as they are fed, and what they become.

The producers in the robot's process (``truth.TruthSampler``, ``estimate.EstimateTicks``)
only read values and pack them, one struct call a sample (``TRUTH_PACKING``,
``ESTIMATE_PACKING``): bytes, which go to a worker as they are, where a tuple of
tuples would cost an object per value to build, to marshal and to free. The writer
unpacks them (``unpack_truth``, ``unpack_estimate``: ``TruthSample``,
``EstimateSample``) and builds the topics' records with this module's functions, in
the worker process when there is one, so the run pays for reading its state and
nothing else. Whichever process writes, the records are the same: a float packs as
the double it is.
"""

from __future__ import annotations

import math
import struct
from typing import Any, Final

from emulator.interfaces import BridgeMode
from emulator.plant.drivetrain import WHEEL_NAMES
from emulator.power.gpio import SWITCH_NAMES
from emulator.world.angles import DEG_PER_RAD, wrap_deg

TRUTH_POSE_TOPIC: Final = "/truth/pose"
TRUTH_BODY_TOPIC: Final = "/truth/body"
TF_TOPIC: Final = "/tf"
TF_STATIC_TOPIC: Final = "/tf_static"
WHEELS_TOPIC: Final = "/truth/wheels"
POWER_TOPIC: Final = "/truth/power"
HOST_POSE_TOPIC: Final = "/host/pose"
HOST_TICK_TOPIC: Final = "/host/tick"
WORLD_FRAME: Final = "world"
ROBOT_FRAME: Final = "robot"

# one wheel: (rim speed mm/s, ground speed mm/s, current A, duty, bridge mode (BridgeMode's
# value), bridge junction temperature C, bridge alert)
WheelSample = tuple[float, float, float, float, int, float, bool]
# the power system: (pack V, open-circuit V, state of charge, battery current A, motor line V,
# logic line V, cutoff on, cutoff transitions, {rail: on})
PowerSample = tuple[float, float, float, float, float, float, bool, int, dict[str, bool]]
# one truth sample: (x m, y m, heading rad), (vx m/s, vy m/s, yaw rate rad/s), the wheels in
# WHEEL_NAMES order, the power system
TruthSample = tuple[tuple[float, float, float], tuple[float, float, float], list[WheelSample],
                    PowerSample]
# one host tick: (script line, estimate x m, y m, heading rad in the world frame,
# truth x m, y m, heading rad, commanded wheel speeds mm/s)
EstimateSample = tuple[int, float, float, float, float, float, float, tuple[int, ...]]

# a TruthSample packed: pose and body (6 doubles); per wheel rim, ground, current, duty,
# bridge mode (a byte), junction temperature, alert; the power system's six doubles, the
# cutoff, its transitions and the rails on as bits in SWITCH_NAMES order
TRUTH_PACKING: Final = struct.Struct("<6d" + "4dBd?" * len(WHEEL_NAMES) + "6d?IH")
# an EstimateSample packed: the script line, six doubles, four commanded speeds
ESTIMATE_PACKING: Final = struct.Struct("<i6d4i")
_WHEEL_VALUES: Final = 7
_POWER_AT: Final = 6 + _WHEEL_VALUES * len(WHEEL_NAMES)


def unpack_truth(data: bytes) -> TruthSample:
    """``TRUTH_PACKING``'s bytes as the sample that was packed."""
    v = TRUTH_PACKING.unpack(data)
    wheels: list[WheelSample] = []
    for i in range(6, _POWER_AT, _WHEEL_VALUES):
        wheels.append((v[i], v[i + 1], v[i + 2], v[i + 3], v[i + 4], v[i + 5], v[i + 6]))
    p = _POWER_AT
    rails = {name: bool(v[p + 8] >> i & 1) for i, name in enumerate(SWITCH_NAMES)}
    return ((v[0], v[1], v[2]), (v[3], v[4], v[5]), wheels,
            (v[p], v[p + 1], v[p + 2], v[p + 3], v[p + 4], v[p + 5], v[p + 6], v[p + 7], rails))


def unpack_estimate(data: bytes) -> EstimateSample:
    """``ESTIMATE_PACKING``'s bytes as the sample that was packed."""
    v = ESTIMATE_PACKING.unpack(data)
    return v[0], v[1], v[2], v[3], v[4], v[5], v[6], (v[7], v[8], v[9], v[10])


# by value: an enum member's ``name`` runs Python code, four times a sample
_MODE_NAMES: Final = {int(m): m.name for m in BridgeMode}


def body_record(pose: tuple[float, float, float],
                body: tuple[float, float, float]) -> dict[str, Any]:
    """``/truth/body``: the body's pose and velocity (schemas.BODY)."""
    x, y, h = pose
    vx, vy, yaw_rate = body
    return {"x_m": x, "y_m": y, "heading_deg": h * DEG_PER_RAD, "vx_m_s": vx, "vy_m_s": vy,
            "yaw_rate_dps": yaw_rate * DEG_PER_RAD}


def wheels_record(wheels: list[WheelSample]) -> dict[str, Any]:
    """``/truth/wheels``: each column in WHEEL_NAMES order (schemas.WHEELS)."""
    rim, ground, slip, cur, duty, mode, temp, alert = [], [], [], [], [], [], [], []
    for u, g, a, d, m, tj, al in wheels:
        rim.append(u)
        ground.append(g)
        slip.append(u - g)
        cur.append(a)
        duty.append(d)
        mode.append(_MODE_NAMES[m])
        temp.append(tj)
        alert.append(al)
    return {"names": list(WHEEL_NAMES), "rim_speed_mm_s": rim, "ground_speed_mm_s": ground,
            "slip_mm_s": slip, "current_a": cur, "duty": duty, "bridge_mode": mode,
            "bridge_temperature_c": temp, "bridge_alert": alert}


def power_record(power: PowerSample) -> dict[str, Any]:
    """``/truth/power``: the pack, the cutoff and the rails (schemas.POWER)."""
    pack_v, ocv_v, soc, current_a, motor_v, logic_v, cutoff_on, transitions, rails = power
    return {"pack_v": pack_v, "ocv_v": ocv_v, "soc": soc, "battery_current_a": current_a,
            "motor_line_v": motor_v, "logic_line_v": logic_v, "cutoff_on": cutoff_on,
            "cutoff_transitions": transitions, "rails": rails}


def tick_record(sample: EstimateSample) -> dict[str, Any]:
    """``/host/tick``: the host's estimate and its error from the truth (schemas.ESTIMATE)."""
    line, x, y, h, tx, ty, th, speeds = sample
    return {"line": line, "x_m": x, "y_m": y, "heading_deg": wrap_deg(h * DEG_PER_RAD),
            "commanded_speeds_mm_s": list(speeds),
            "error_position_m": math.hypot(x - tx, y - ty),
            "error_heading_deg": abs(wrap_deg((h - th) * DEG_PER_RAD))}
