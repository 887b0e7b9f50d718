"""The built-in scenario sections: every parameter of one robot and its world, with defaults.

Parameters of a part are declared beside the part where the part takes them whole
(``MotorParams`` in emulator/plant/motor.py, ``HBridgeParams`` in hbridge.py, the motor
controller's in emulator/firmware/motor_params.py, the sensor module's in
emulator/sensors/params.py); this module lists them in ``Scenario`` and declares the rest. Each default's source note: (T) thesis, (D) datasheet, (A) assumption.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from emulator.chips import as1540 as _as1540
from emulator.firmware.motor_params import MotorControllerParams
from emulator.params import ParamError, param, section
from emulator.plant import acs712 as _acs712
from emulator.plant import adc as _adc
from emulator.plant import drivetrain as _dt
from emulator.plant import encoder as _enc
from emulator.plant import wheel as _wheel
from emulator.plant.hbridge import HBridgeParams
from emulator.plant.motor import MotorParams
from emulator.power import battery as _bat
from emulator.power import cutoff as _cut
from emulator.power import rails as _rails
from emulator.sensors.params import SensorModuleParams
from emulator.world import body as _body
from emulator.world import truth as _truth


@dataclass
class PhysicsParams:
    """Fixed-step integration of drive train, body and power."""

    # 2 ms: the fastest dynamics (a free wheel's mechanical time constant, the tyre's
    # implicit contact) stay well resolved, and half the steps of 1 ms keep the whole robot
    # fast; 1 ms gives the same step response and tracking within the tests' tolerances
    step_s: float = param(0.002, unit="s", gt=0.0, max=0.005,
                          doc="physics step (one clock event per step)")


@dataclass
class RobotParams:
    """Chassis (hardware.md section 1)."""

    mass_kg: float = param(_body.MASS_KG, unit="kg", gt=0.0, doc="empty mass (T)")
    payload_kg: float = param(0.0, unit="kg", min=0.0, max=10.0, doc="added payload, about 3 kg max (T)")
    yaw_inertia_kg_m2: float = param(_body.YAW_INERTIA_KG_M2, unit="kg m^2", gt=0.0,
                                     doc="moment of inertia about z, empty robot (A)")
    track_mm: float = param(_dt.TRACK_M * 1000, unit="mm", gt=50.0, max=1000.0,
                            doc="true distance between left and right wheel contacts (T)")
    wheelbase_mm: float = param(_dt.WHEELBASE_M * 1000, unit="mm", gt=0.0, max=1000.0,
                                doc="distance between front and rear axles (A)")
    start_x_m: float = param(0.0, unit="m", doc="initial position x in the arena")
    start_y_m: float = param(0.0, unit="m", doc="initial position y in the arena")
    start_heading_deg: float = param(0.0, unit="deg", doc="initial heading, CCW from +x")


@dataclass
class WheelParams:
    """Wheels in protocol order: left front, left rear, right front, right rear."""

    diameters_mm: tuple[float, float, float, float] = param(
        _dt.MEASURED_DIAMETERS_MM, unit="mm", min=50.0, max=200.0,
        doc="true effective rolling diameters (T, measured); odometry assumes 114")
    inertia_kg_m2: float = param(_wheel.WHEEL_INERTIA_KG_M2, unit="kg m^2", gt=0.0,
                                 doc="wheel's own inertia, without the motor (A)")


@dataclass
class TyreParams:
    """Tyre-floor contact (A)."""

    mu: float = param(_body.MU_LONGITUDINAL, unit="", gt=0.0, max=2.0, doc="longitudinal friction coefficient")
    slip_stiffness_per_n: float = param(_body.SLIP_STIFFNESS_PER_N, unit="1/slip", gt=0.0,
                                        doc="force per newton of load per unit slip ratio")
    effective_track_factor: float = param(
        _body.EFFECTIVE_TRACK_FACTOR, unit="", min=1.0, max=3.0,
        doc="skid-steer effective track / geometric track; sets the lateral friction")
    v_min_m_s: float = param(_body.V_MIN_M_S, unit="m/s", gt=0.0, doc="slip-ratio reference floor")
    floor_mu_sigma: float = param(_body.FLOOR_MU_SIGMA, unit="", min=0.0, max=0.5,
                                  doc="floor friction variation, relative sigma per cell (0: uniform)")
    floor_cell_mm: float = param(_body.FLOOR_CELL_M * 1000.0, unit="mm", gt=0.0, max=1000.0,
                                 doc="floor length over which the friction is one draw")


@dataclass
class CurrentSensorParams:
    """ACS712ELCTR-05B per motor (datasheet)."""

    sensitivity_v_per_a: float = param(_acs712.SENSITIVITY_V_PER_A, unit="V/A", gt=0.0, doc="nominal sensitivity")
    gain_error_max: float = param(_acs712.TOTAL_ERROR, unit="", min=0.0, max=0.2,
                                  doc="per-part gain error, uniform within +-this")
    offset_sigma_v: float = param(_acs712.OFFSET_SIGMA_V, unit="V", min=0.0, doc="per-part zero offset sigma (A)")
    noise_pp_v: float = param(_acs712.NOISE_PP_V, unit="V", min=0.0, doc="peak-to-peak output noise")


@dataclass
class McuAdcParams:
    """Motor controller MCU's ADC (Kinetis L), current channels."""

    bits: int = param(_adc.ADC_BITS, unit="bit", choices=(8, 10, 12, 16), doc="single-ended resolution (A)")
    vref_v: float = param(_adc.ADC_VREF_V, unit="V", gt=0.0, doc="VREFH (A)")


@dataclass
class EncoderParams:
    """AS5306 on a 36-pole-pair ring."""

    counts_per_rev: int = param(_enc.COUNTS_PER_REV, unit="counts", min=1, doc="quadrature counts per wheel revolution (T)")


@dataclass
class BatteryParams:
    """Two 3S LiPo packs in parallel (hardware.md section 2)."""

    initial_soc: float = param(0.9, unit="", min=0.0, max=1.0, doc="state of charge at start")
    cells: int = param(_bat.CELLS_SERIES, unit="", min=1, max=12, doc="cells in series")
    packs: int = param(_bat.PACKS_PARALLEL, unit="", min=1, max=8, doc="packs in parallel")
    pack_capacity_ah: float = param(_bat.PACK_CAPACITY_AH, unit="Ah", gt=0.0, doc="capacity of one pack")
    pack_resistance_ohm: float = param(_bat.PACK_RESISTANCE_OHM, unit="ohm", min=0.0, doc="internal resistance of one pack (A)")
    wiring_resistance_ohm: float = param(_bat.WIRING_RESISTANCE_OHM, unit="ohm", min=0.0,
                                         doc="wiring, fuse and switches (A)")


@dataclass
class PowerParams:
    """Cutoff comparator, loads, and the host's switches at start."""

    cutoff_off_v: float = param(_cut.OFF_BELOW_V, unit="V", gt=0.0, doc="lines cut below this pack voltage (T)")
    cutoff_on_v: float = param(_cut.ON_AT_V, unit="V", gt=0.0, doc="lines reconnected at this pack voltage (T)")
    logic_base_current_a: float = param(_rails.LOGIC_BASE_CURRENT_A, unit="A", min=0.0,
                                        doc="host computer and regulators on the logic line (A)")
    sensor_module_current_a: float = param(_rails.MODULE_CURRENT_A["sensor_power"], unit="A", min=0.0, doc="(A)")
    motor_logic_current_a: float = param(_rails.MODULE_CURRENT_A["motor_logic_power"], unit="A", min=0.0, doc="(A)")
    aux_current_a: float = param(_rails.AUX_CURRENT_A, unit="A", min=0.0, doc="auxiliary line, always on (A)")
    sensor_power: bool = param(True, doc="host switch state at start")
    motor_logic_power: bool = param(True, doc="host switch state at start")
    motor_power: bool = param(True, doc="host switch state at start")

    def check(self) -> None:
        if not self.cutoff_on_v > self.cutoff_off_v:
            raise ParamError("cutoff_on_v", f"must be above cutoff_off_v ({self.cutoff_off_v} V)")


@dataclass
class As1540Params:
    """Battery ADC at 0x48 (hardware.md section 2)."""

    vref_v: float = param(_as1540.VREF_V, unit="V", gt=0.0, doc="internal reference, actual value")
    noise_lsb: float = param(_as1540.NOISE_LSB, unit="LSB", min=0.0, doc="conversion noise sigma (A)")
    dividers: tuple[float, float, float, float] = param(
        tuple(c.divider for c in _as1540.CHANNELS), unit="", min=1.0,
        doc="CH0..CH3 input dividers: cell 1 tap, cell 2 tap, pack, logic line")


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


@dataclass
class EnvironmentParams:
    """Earth's field, gravity, temperatures."""

    gravity_mps2: float = param(_body.GRAVITY_MPS2, unit="m/s^2", gt=0.0, doc="")
    magnetic_field_gauss: float = param(_truth.FIELD_TOTAL_GAUSS, unit="gauss", min=0.0, max=2.0, doc="total intensity (A)")
    magnetic_inclination_deg: float = param(_truth.FIELD_INCLINATION_DEG, unit="deg", min=-90.0, max=90.0,
                                            doc="dip below horizontal (A)")
    magnetic_azimuth_deg: float = param(0.0, unit="deg", doc="arena +x axis, degrees east of magnetic north")
    board_temperature_c: float = param(_truth.AMBIENT_C, unit="degC", min=-40.0, max=85.0, doc="")
    probe_temperature_c: float = param(_truth.AMBIENT_C, unit="degC", min=-55.0, max=125.0, doc="")


@dataclass
class Scenario:
    """One emulated robot and its world."""

    seed: int = param(0, unit="", min=0, doc="root of every random stream")
    unit_seed: int = param(-1, unit="", min=-1,
                           doc="which physical robot: root of the parts' manufacturing draws "
                               "(sensor scale factors, cross-axis, bias tempco); -1: from seed, "
                               "so each seed is another robot")
    physics: PhysicsParams = section(PhysicsParams)
    robot: RobotParams = section(RobotParams)
    wheels: WheelParams = section(WheelParams)
    motor: MotorParams = section(MotorParams)
    tyre: TyreParams = section(TyreParams)
    hbridge: HBridgeParams = section(HBridgeParams)
    current_sensor: CurrentSensorParams = section(CurrentSensorParams)
    mcu_adc: McuAdcParams = section(McuAdcParams)
    encoder: EncoderParams = section(EncoderParams)
    battery: BatteryParams = section(BatteryParams)
    power: PowerParams = section(PowerParams)
    as1540: As1540Params = section(As1540Params)
    arena: ArenaParams = section(ArenaParams)
    environment: EnvironmentParams = section(EnvironmentParams)
    motor_controller: MotorControllerParams = section(MotorControllerParams)
    sensor_module: SensorModuleParams = section(SensorModuleParams)
    # [[faults]] tables: (kind, params), applied by the Emulator (docs/faults.md)
    faults: list[tuple[str, dict[str, Any]]] = field(default_factory=list,
                                                     metadata={"internal": True})
    source: str = field(default="<defaults>", metadata={"internal": True})

    def check(self) -> None:
        r, a = self.robot, self.arena
        if a.walls:
            if not a.x_min_m < r.start_x_m < a.x_max_m:
                raise ParamError("robot.start_x_m", f"must be inside the arena walls "
                                 f"({a.x_min_m:g} .. {a.x_max_m:g} m), got {r.start_x_m!r}")
            if not a.y_min_m < r.start_y_m < a.y_max_m:
                raise ParamError("robot.start_y_m", f"must be inside the arena walls "
                                 f"({a.y_min_m:g} .. {a.y_max_m:g} m), got {r.start_y_m!r}")
        for i, b in enumerate(a.boxes):
            if b.x_min_m <= r.start_x_m <= b.x_max_m and b.y_min_m <= r.start_y_m <= b.y_max_m:
                raise ParamError("robot.start_x_m", f"the start ({r.start_x_m:g}, {r.start_y_m:g}) m "
                                 f"is inside arena.boxes[{i}]")
