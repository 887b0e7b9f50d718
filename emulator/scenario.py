"""Scenario: every parameter of one emulated robot, as a tree of dataclasses with defaults.

A scenario file is TOML whose tables mirror the tree; anything left out keeps its
default. Validation comes from the dataclass fields themselves: the annotated type,
and the field metadata written with ``param(default, unit=, min=, max=, choices=,
doc=)``. An unknown key, a wrong type or an impossible value raises ``ScenarioError``
naming the key path (``wheels.diameters_mm[2]``) and the file.

Adding a section (firmware engineers)::

    from emulator.scenario import param, register_section

    @register_section("motor_controller")
    @dataclass
    class MotorControllerParams:
        control_period_s: float = param(0.01, unit="s", min=0.0005, doc="PID period")

The section is then accepted in scenario files as ``[motor_controller]`` and reached as
``scenario.motor_controller`` (or ``scenario.section("motor_controller")``); the module
that declares it must be imported before a scenario is loaded - ``PLUGIN_MODULES``
lists the ones the loader imports itself. Regenerate docs/scenario.md afterwards
(``python docs/gen_scenario_md.py``); a test fails while it is stale.

Cross-field rules: a section class may define ``check(self) -> None`` that raises
``ParamError(field_name, message)``.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.resources
import math
import tomllib
import types
import typing
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from emulator.chips import as1540 as _as1540
from emulator.plant import acs712 as _acs712
from emulator.plant import adc as _adc
from emulator.plant import drivetrain as _dt
from emulator.plant import encoder as _enc
from emulator.plant import hbridge as _hb
from emulator.plant import motor as _motor
from emulator.plant import wheel as _wheel
from emulator.power import battery as _bat
from emulator.power import cutoff as _cut
from emulator.power import rails as _rails
from emulator.world import body as _body
from emulator.world import truth as _truth

T = TypeVar("T")

# Modules that declare their own sections with @register_section; imported (if present)
# before a scenario is loaded or documented.
PLUGIN_MODULES = ("emulator.firmware.motor_controller", "emulator.firmware.sensor_module")


class ScenarioError(ValueError):
    """Bad scenario input. ``key`` is the dotted key path, ``file`` where it came from."""

    def __init__(self, key: str, message: str, file: str) -> None:
        self.key = key
        self.file = file
        self.reason = message
        where = f"{file}: " if file else ""
        super().__init__(f"{where}{key}: {message}" if key else f"{where}{message}")


class ParamError(ValueError):
    """Raised by a section's ``check()``; the loader turns it into a ScenarioError."""

    def __init__(self, name: str, message: str) -> None:
        self.name = name
        super().__init__(message)


def param(
    default: Any,
    *,
    unit: str = "",
    doc: str = "",
    min: float | None = None,  # noqa: A002 - reads naturally at the call sites
    max: float | None = None,  # noqa: A002
    gt: float | None = None,
    choices: tuple[Any, ...] | None = None,
) -> Any:
    """A scenario field: default, unit, doc, and bounds (``min``/``max`` inclusive, ``gt`` exclusive)."""
    meta = {"unit": unit, "doc": doc, "min": min, "max": max, "gt": gt, "choices": choices}
    if isinstance(default, list):
        return field(default_factory=lambda: list(default), metadata=meta)
    return field(default=default, metadata=meta)


def section(cls: type[T], doc: str = "") -> Any:
    return field(default_factory=cls, metadata={"doc": doc or (cls.__doc__ or "").strip()})


_REGISTRY: dict[str, type] = {}


def register_section(name: str) -> Callable[[type[T]], type[T]]:
    """Class decorator: make dataclass ``cls`` the scenario section ``name``."""

    def deco(cls: type[T]) -> type[T]:
        if not dataclasses.is_dataclass(cls):
            raise TypeError(f"register_section({name!r}): {cls.__name__} is not a dataclass")
        if name in {f.name for f in dataclasses.fields(Scenario)}:
            raise ValueError(f"section name {name!r} is a built-in section")
        prev = _REGISTRY.get(name)
        if prev is not None and prev.__qualname__ != cls.__qualname__:
            raise ValueError(f"section {name!r} registered twice ({prev.__qualname__}, {cls.__qualname__})")
        _REGISTRY[name] = cls
        return cls

    return deco


def registered_sections() -> dict[str, type]:
    _import_plugins()
    return dict(_REGISTRY)


def _import_plugins() -> None:
    for mod in PLUGIN_MODULES:
        try:
            importlib.import_module(mod)
        except ImportError:
            pass  # that firmware does not exist yet


# ---------------------------------------------------------------------------------
# The built-in sections
# ---------------------------------------------------------------------------------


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
class MotorParams:
    """Pololu 37D 67:1 gearmotor, same for all four except the per-motor CW/CCW asymmetry (hardware.md section 3)."""

    resistance_ohm: float = param(_motor.RESISTANCE_OHM, unit="ohm", gt=0.0, doc="armature resistance")
    ke_v_s_rad: float = param(_motor.KE_V_S_RAD, unit="V s/rad", gt=0.0,
                              doc="back-EMF constant = torque constant, at the motor shaft")
    friction_nm: float = param(_motor.FRICTION_NM, unit="N m", min=0.0, doc="Coulomb friction at the motor shaft")
    gear_ratio: float = param(_motor.GEAR_RATIO, unit="", gt=0.0, doc="gearbox reduction")
    gear_efficiency: float = param(_motor.GEAR_EFFICIENCY, unit="", gt=0.0, max=1.0,
                                   doc="gearbox efficiency, applied at all loads")
    rotor_inertia_kg_m2: float = param(_motor.ROTOR_INERTIA_KG_M2, unit="kg m^2", min=0.0,
                                       doc="rotor inertia at the motor shaft (A)")
    k_cw_ccw: tuple[float, float, float, float] = param(
        (_motor.K_CW_CCW,) * 4, unit="", min=-0.2, max=0.2,
        doc="per motor (LF, LR, RF, RR): (K_CW - K_CCW) / K of the torque = back-EMF "
            "constant, CW facing the output shaft; forward turns the left shafts CCW and "
            "the right CW (A, docs/plant.md)")
    friction_cw_ccw: tuple[float, float, float, float] = param(
        (_motor.FRICTION_CW_CCW,) * 4, unit="", min=-0.5, max=0.5,
        doc="per motor (LF, LR, RF, RR): (friction_CW - friction_CCW) / friction_nm (A)")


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


@dataclass
class HBridgeParams:
    """TB6569FG pair per motor (hardware.md section 3)."""

    ron_ohm: float = param(_hb.RON_OHM, unit="ohm", min=0.0, doc="ON resistance of one bridge, upper + lower (A)")
    peak_current_a: float = param(_hb.PEAK_CURRENT_A, unit="A", gt=0.0, doc="per-bridge peak; the pair trips above twice this")
    average_current_a: float = param(_hb.AVERAGE_CURRENT_A, unit="A", gt=0.0,
                                     doc="per-bridge average rating; sustained above it the thermal protection trips")
    undervoltage_v: float = param(_hb.UNDERVOLTAGE_V, unit="V", min=0.0, doc="outputs off below this motor-line voltage")
    thermal_shutdown_c: float = param(_hb.THERMAL_SHUTDOWN_C, unit="degC", gt=30.0, doc="junction trip temperature (A)")
    thermal_hysteresis_c: float = param(_hb.THERMAL_HYSTERESIS_C, unit="K", min=0.0,
                                        doc="cooling needed before ALERT can be cleared (A)")
    thermal_tau_s: float = param(_hb.THERMAL_TAU_S, unit="s", gt=0.0, doc="thermal time constant (A)")
    overcurrent_time_s: float = param(_hb.OVERCURRENT_TIME_S, unit="s", gt=0.0, doc="overcurrent detection time (A)")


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


@dataclass
class BoxParams:
    """An axis-aligned box obstacle."""

    x_min_m: float = param(0.0, unit="m", doc="")
    y_min_m: float = param(0.0, unit="m", doc="")
    x_max_m: float = param(0.1, unit="m", doc="")
    y_max_m: float = param(0.1, unit="m", doc="")

    def check(self) -> None:
        if not self.x_max_m > self.x_min_m:
            raise ParamError("x_max_m", "must be greater than x_min_m")
        if not self.y_max_m > self.y_min_m:
            raise ParamError("y_max_m", "must be greater than y_min_m")


@dataclass
class ArenaParams:
    """Rectangular walls (the robot starts inside) and box obstacles."""

    walls: bool = param(True, doc="false: open floor, no walls")
    x_min_m: float = param(-2.0, unit="m", doc="wall at x = x_min_m")
    x_max_m: float = param(2.0, unit="m", doc="wall at x = x_max_m")
    y_min_m: float = param(-2.0, unit="m", doc="wall at y = y_min_m")
    y_max_m: float = param(2.0, unit="m", doc="wall at y = y_max_m")
    boxes: list[BoxParams] = param([], doc="obstacles, as [[arena.boxes]] tables")

    def check(self) -> None:
        if not self.x_max_m > self.x_min_m:
            raise ParamError("x_max_m", "must be greater than x_min_m")
        if not self.y_max_m > self.y_min_m:
            raise ParamError("y_max_m", "must be greater than y_min_m")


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
    # registered sections (not a scenario key)
    extra: dict[str, Any] = field(default_factory=dict, metadata={"internal": True})
    # [[faults]] tables: (kind, params), applied by the Emulator (docs/faults.md)
    faults: list[tuple[str, dict[str, Any]]] = field(default_factory=list,
                                                     metadata={"internal": True})
    source: str = field(default="<defaults>", metadata={"internal": True})

    def section(self, name: str) -> Any:
        if name in self.extra:
            return self.extra[name]
        if name in {f.name for f in dataclasses.fields(self)}:
            return getattr(self, name)
        raise KeyError(f"no scenario section {name!r}")

    def __getattr__(self, name: str) -> Any:
        extra = self.__dict__.get("extra")
        if extra is not None and name in extra:
            return extra[name]
        raise AttributeError(name)


# ---------------------------------------------------------------------------------
# Loading and validation
# ---------------------------------------------------------------------------------

DEFAULT_SCENARIO = "default.toml"
ScenarioSource = str | Path | Mapping[str, Any] | Scenario | None


def load_scenario(source: ScenarioSource = None, *, seed: int | None = None) -> Scenario:
    """Build a Scenario from a TOML path, a dict of the same shape, or None (the embedded
    default, emulator/scenarios/default.toml). ``seed`` overrides the file's ``seed``."""
    if isinstance(source, Scenario):
        sc = source
    elif source is None:
        text = importlib.resources.files("emulator.scenarios").joinpath(DEFAULT_SCENARIO).read_text()
        sc = _from_toml_text(text, f"emulator/scenarios/{DEFAULT_SCENARIO}")
    elif isinstance(source, Mapping):
        sc = from_dict(source, file="<dict>")
    else:
        path = Path(source)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as e:
            raise ScenarioError("", f"cannot read scenario: {e.strerror}", str(path)) from e
        sc = _from_toml_text(text, str(path))
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ScenarioError("seed", f"must be a non-negative integer, got {seed!r}", "<argument>")
        sc = dataclasses.replace(sc, seed=seed)
    return sc


def _from_toml_text(text: str, file: str) -> Scenario:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError("", f"not valid TOML: {e}", file) from e
    return from_dict(data, file=file)


def from_dict(data: Mapping[str, Any], *, file: str = "<dict>") -> Scenario:
    sections = registered_sections()
    data = dict(data)
    extra_data = {k: data.pop(k) for k in list(data) if k in sections}
    fault_tables = data.pop("faults", [])
    sc = _build(Scenario, data, "", file)
    sc.faults = _fault_tables(fault_tables, file)
    for name, cls in sections.items():
        raw = extra_data.get(name, {})
        if not isinstance(raw, Mapping):
            raise ScenarioError(name, f"must be a table, got {_tname(raw)}", file)
        sc.extra[name] = _build(cls, raw, name, file)
    sc.source = file
    return sc


def _fault_tables(raw: Any, file: str) -> list[tuple[str, dict[str, Any]]]:
    from emulator.faults import FaultError, scenario_fault

    if not isinstance(raw, list):
        raise ScenarioError("faults", f"must be an array of tables ([[faults]]), got {_tname(raw)}",
                            file)
    out = []
    for i, entry in enumerate(raw):
        try:
            out.append(scenario_fault(entry, f"faults[{i}]"))
        except FaultError as e:
            raise ScenarioError(f"faults[{i}]", str(e), file) from None
    return out


def _key(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def _fields(cls: type) -> list[tuple[dataclasses.Field[Any], Any]]:
    hints = typing.get_type_hints(cls)
    return [(f, hints[f.name]) for f in dataclasses.fields(cls) if not f.metadata.get("internal")]


def _build(cls: type[T], data: Mapping[str, Any], prefix: str, file: str) -> T:
    known = {f.name: (f, tp) for f, tp in _fields(cls)}
    for k in data:
        if k not in known:
            near = ", ".join(sorted(known))
            raise ScenarioError(_key(prefix, k), f"unknown key (known here: {near})", file)
    kwargs: dict[str, Any] = {}
    for name, (f, tp) in known.items():
        if name in data:
            kwargs[name] = _convert(data[name], tp, f.metadata, _key(prefix, name), file)
    try:
        obj = cls(**kwargs)
    except (ValueError, TypeError) as e:
        # a section's own __post_init__ validation: name at least the section
        raise ScenarioError(prefix, str(e), file) from e
    check = getattr(obj, "check", None)
    if check is not None:
        try:
            check()
        except ParamError as e:
            raise ScenarioError(_key(prefix, e.name), str(e), file) from e
    return obj


def _tname(v: Any) -> str:
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, int):
        return "integer"
    if isinstance(v, float):
        return "float"
    if isinstance(v, str):
        return "string"
    if isinstance(v, list):
        return "array"
    if isinstance(v, Mapping):
        return "table"
    return type(v).__name__


def _convert(v: Any, tp: Any, meta: Mapping[str, Any], key: str, file: str) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(v, Mapping):
            raise ScenarioError(key, f"must be a table, got {_tname(v)}", file)
        return _build(tp, v, key, file)  # type: ignore[arg-type]
    if origin in (tuple, list):
        if not isinstance(v, list | tuple):
            raise ScenarioError(key, f"must be an array, got {_tname(v)}", file)
        args = typing.get_args(tp)
        if origin is tuple and not (len(args) == 2 and args[1] is Ellipsis):
            if len(v) != len(args):
                raise ScenarioError(key, f"must have {len(args)} elements, got {len(v)}", file)
            elem_types = list(args)
        else:
            elem_types = [args[0]] * len(v)
        out = [_convert(x, et, meta, f"{key}[{i}]", file) for i, (x, et) in enumerate(zip(v, elem_types, strict=True))]
        return tuple(out) if origin is tuple else out
    if origin in (typing.Union, types.UnionType):
        raise TypeError(f"{key}: union types are not supported in scenarios")
    return _scalar(v, tp, meta, key, file)


def _scalar(v: Any, tp: Any, meta: Mapping[str, Any], key: str, file: str) -> Any:
    if tp is bool:
        if not isinstance(v, bool):
            raise ScenarioError(key, f"must be a boolean, got {_tname(v)} {v!r}", file)
        return v
    if tp is int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise ScenarioError(key, f"must be an integer, got {_tname(v)} {v!r}", file)
    elif tp is float:
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ScenarioError(key, f"must be a number, got {_tname(v)} {v!r}", file)
        v = float(v)
        if not math.isfinite(v):
            raise ScenarioError(key, f"must be finite, got {v!r}", file)
    elif tp is str:
        if not isinstance(v, str):
            raise ScenarioError(key, f"must be a string, got {_tname(v)} {v!r}", file)
    else:
        raise TypeError(f"{key}: unsupported scenario type {tp!r}")
    unit = f" {meta.get('unit')}" if meta.get("unit") else ""
    choices = meta.get("choices")
    if choices is not None and v not in choices:
        raise ScenarioError(key, f"must be one of {', '.join(map(str, choices))}, got {v!r}", file)
    lo, hi, gt = meta.get("min"), meta.get("max"), meta.get("gt")
    if lo is not None and v < lo:
        raise ScenarioError(key, f"must be >= {lo}{unit}, got {v!r}", file)
    if gt is not None and not v > gt:
        raise ScenarioError(key, f"must be > {gt}{unit}, got {v!r}", file)
    if hi is not None and v > hi:
        raise ScenarioError(key, f"must be <= {hi}{unit}, got {v!r}", file)
    return v


# ---------------------------------------------------------------------------------
# Documentation
# ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class ParamDoc:
    key: str
    type: str
    unit: str
    default: str
    range: str
    doc: str


def _type_str(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"array of {_type_str(args[0])}"
        return f"array of {len(args)} {_type_str(args[0])}"
    if origin is list:
        (a,) = typing.get_args(tp)
        return "array of tables" if dataclasses.is_dataclass(a) else f"array of {_type_str(a)}"
    return {bool: "boolean", int: "integer", float: "float", str: "string"}.get(tp, str(tp))


def _range_str(meta: Mapping[str, Any]) -> str:
    parts = []
    if meta.get("choices") is not None:
        parts.append("one of " + ", ".join(map(str, meta["choices"])))
    if meta.get("gt") is not None:
        parts.append(f"> {meta['gt']:g}")
    if meta.get("min") is not None:
        parts.append(f">= {meta['min']:g}")
    if meta.get("max") is not None:
        parts.append(f"<= {meta['max']:g}")
    return ", ".join(parts)


def _default_str(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, tuple | list):
        return "[" + ", ".join(_default_str(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def iter_params(cls: type, prefix: str = "") -> Iterator[tuple[str, str, list[ParamDoc]]]:
    """(section key, section doc, its scalar parameters) for ``cls`` and its sub-sections."""
    rows: list[ParamDoc] = []
    subs: list[tuple[str, type]] = []
    default_obj = cls()
    for f, tp in _fields(cls):
        key = _key(prefix, f.name)
        if dataclasses.is_dataclass(tp):
            subs.append((key, tp))  # type: ignore[arg-type]
            continue
        origin = typing.get_origin(tp)
        if origin is list and dataclasses.is_dataclass(typing.get_args(tp)[0]):
            subs.append((key + "[]", typing.get_args(tp)[0]))
        rows.append(ParamDoc(key, _type_str(tp), f.metadata.get("unit", ""),
                             _default_str(getattr(default_obj, f.name)),
                             _range_str(f.metadata), f.metadata.get("doc", "")))
    yield prefix, (cls.__doc__ or "").strip(), rows
    for key, sub in subs:
        yield from iter_params(sub, key)


def scenario_markdown() -> str:
    lines = [
        "# Scenario parameters",
        "",
        "Generated by `python docs/gen_scenario_md.py` from the dataclasses in",
        "`emulator/scenario.py` (and sections registered by other modules); do not edit.",
        "",
        "A scenario is a TOML file; every key is optional. Unknown keys, wrong types and",
        "values out of range are errors naming the key and the file. Marks: (T) thesis,",
        "(D) datasheet, (A) assumption.",
        "",
    ]
    groups = list(iter_params(Scenario))
    for name, cls in sorted(registered_sections().items()):
        groups.extend(iter_params(cls, name))
    for key, doc, rows in groups:
        if not rows:
            continue
        lines.append(f"## `[{key}]`" if key else "## top level")
        lines.append("")
        if doc:
            lines.extend([doc, ""])
        lines.append("| key | type | unit | default | range | description |")
        lines.append("|---|---|---|---|---|---|")
        for r in rows:
            lines.append(f"| `{r.key}` | {r.type} | {r.unit} | {r.default} | {r.range} | {r.doc} |")
        lines.append("")
    return "\n".join(lines)
