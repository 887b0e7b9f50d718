"""Scenario parameters of the sensor module and its chips, as dataclasses.

Every default is marked in docs/sensors.md as (T) thesis, (D) datasheet or
driver, (A) our assumption. A scenario's ``[sensor_module]`` section maps onto
``SensorModuleParams`` with ``SensorModuleParams.from_dict``; nested tables
(``[sensor_module.l3gd20]`` ...) map onto the nested dataclasses. Unknown keys
are rejected so a typo in a scenario is an error, not a silently ignored value.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any, TypeVar

T = TypeVar("T")

Vec3 = tuple[float, float, float]


@dataclass
class InertialParams:
    """Error model of a three-axis sensor, in its natural unit (g, dps or gauss)."""

    bias: Vec3 = (0.0, 0.0, 0.0)           # fixed bias added to every chip of this kind
    bias_sigma: float = 0.0                 # turn-on bias drawn per chip and axis
    scale_error: Vec3 = (0.0, 0.0, 0.0)     # fixed sensitivity error (fraction)
    scale_sigma: float = 0.0                # drawn per chip and axis (fraction)
    cross_axis_sigma: float = 0.0           # off-diagonal terms drawn per chip (fraction)
    noise_density: float = 0.0              # white noise, unit/sqrt(Hz)
    bias_instability: float = 0.0           # Gauss-Markov stationary sigma, unit
    bias_tau_s: float = 100.0               # Gauss-Markov correlation time
    bias_tempco: Vec3 = (0.0, 0.0, 0.0)     # fixed bias change per degC
    bias_tempco_sigma: float = 0.0          # drawn per chip and axis, unit/degC
    scale_tempco: float = 0.0               # sensitivity change per degC (fraction)
    t_ref_c: float = 25.0                   # temperature of zero temperature error

    @classmethod
    def ideal(cls) -> InertialParams:
        """No error at all: tests of formats and scale factors use it."""
        return cls()


def lis3dh_defaults() -> InertialParams:
    return InertialParams(
        bias_sigma=0.020,            # (T) zero-g offset about +-40 mg, taken as 2 sigma
        scale_sigma=0.01,            # (A)
        cross_axis_sigma=0.005,      # (A)
        noise_density=400e-6,        # (T) about +-8 mg at 100 Hz, 2 g, HR ~ 3 sigma of 2.8 mg
        bias_instability=0.0005,     # (A)
        bias_tempco_sigma=0.0005,    # (T) +-0.5 mg/degC
        scale_tempco=0.0001,         # (T) 0.01 %/degC
    )


def l3gd20_defaults() -> InertialParams:
    return InertialParams(
        bias_sigma=3.0,              # (A) zero-rate level, within the +-10 dps of (T)
        scale_sigma=0.01,            # (A)
        cross_axis_sigma=0.01,       # (A)
        noise_density=0.03,          # (D) 0.03 dps/sqrt(Hz)
        bias_instability=0.01,       # (A) tuned later against the thesis's drift table
        bias_tau_s=100.0,            # (A)
        bias_tempco_sigma=0.035,     # (T) +-0.03..0.04 dps/degC
        scale_tempco=0.0002,         # (D) 0.02 %/degC; the thesis's "2 %/degC" reads as a typo
    )


def max21000_defaults() -> InertialParams:
    return InertialParams(
        bias_sigma=0.25,             # (T) offset +-0.5 dps, taken as 2 sigma
        scale_sigma=0.01,            # (A)
        cross_axis_sigma=0.01,       # (A)
        noise_density=0.009,         # (D) 9 mdps/sqrt(Hz)
        bias_instability=0.005,      # (A)
        bias_tau_s=100.0,            # (A)
        bias_tempco_sigma=0.016,     # (T) up to +-2 dps over -40..85 degC
        scale_tempco=0.0002,         # (A)
    )


def hmc5883l_defaults() -> InertialParams:
    return InertialParams(
        bias_sigma=0.01,             # (A) residual offset / hard iron of the board, gauss
        scale_sigma=0.02,            # (A)
        cross_axis_sigma=0.01,       # (A)
        noise_density=0.0007,        # (D) noise floor about 2 mG at 15 Hz
        bias_tempco_sigma=0.0001,    # (A)
        scale_tempco=-0.003,         # (A) uncompensated gain drift, about -0.3 %/degC
    )


@dataclass
class ProximityParams:
    """VCNL4020 proximity and ambient light (hardware.md fit, per-sensor offset)."""

    fit_a: float = 0.943             # (T-fit) counts * m^2
    fit_angle_k: float = 1.24        # (T-fit) cos(k * theta)
    fit_c: float = -16.0             # (T-fit) counts
    led_ref_ma: int = 200            # (A) LED current the fit was made at; counts scale with current
    noise_var: float = 21.0          # (T-fit) counts^2
    offset_mean: float = 30.0        # (A) per-sensor offset (cover crosstalk), counts
    offset_sigma: float = 10.0       # (A) drawn per sensor
    ambient_lux: float = 100.0       # scenario ambient light
    als_noise_frac: float = 0.01     # (A) relative ALS noise
    od_conversion_s: float = 0.0005  # (A) an on-demand proximity measurement's duration


@dataclass
class TemperatureParams:
    """TMP421 local (board) and remote-diode (probe) channels."""

    local_offset_c: float = 0.0      # (A)
    remote_offset_c: float = 0.0     # (A) n-factor / series resistance error
    noise_c: float = 0.03            # (A) per conversion
    probe_connected: bool = True     # False: remote channel reports OPEN


@dataclass
class DigitalProximityParams:
    """Sharp GP2Y0D340K detectors."""

    detect_m: float = 0.40           # (T) detection within 40 cm
    hysteresis_m: float = 0.01       # (A) release 1 cm further out


CHIP_NAMES: tuple[str, ...] = (
    "lis3dh_0", "lis3dh_1", "l3gd20_0", "l3gd20_1", "max21000_0", "max21000_1",
    "hmc5883l", "tmp421",
    "max4562_0", "max4562_1", "max4562_2", "max4562_3",
    *(f"vcnl4020_{i}" for i in range(12)),
    "gp2y0d340k_0", "gp2y0d340k_1",
)


@dataclass
class SensorModuleParams:
    """The ``sensor_module`` scenario section."""

    absent: list[str] = field(default_factory=list)          # chips not fitted (CHIP_NAMES)
    stuck_closed: list[int] = field(default_factory=list)    # sensor indices whose branch switch is stuck closed
    internal_bus_hz: int = 100_000                           # (A) internal I2C clock
    accel_fs_g: int = 2                                      # boot IMU configuration (issue 5)
    gyro_fs_dps: int = 250
    odr_hz: int = 100
    mag_odr_hz: float = 15.0                                 # HMC5883L rate used by the firmware (D default)
    temp_period_s: float = 0.5                               # (A) temperature read period
    sweep_pause_s: float = 0.0                               # (A) idle time between proximity sweeps
    vcnl_prox_rate: int = 7                                  # PROX_RATE code: 7 = 250 measurements/s
    vcnl_led_ma: int = 200                                   # (A) IR LED current the firmware sets
    lis3dh: InertialParams = field(default_factory=lis3dh_defaults)
    l3gd20: InertialParams = field(default_factory=l3gd20_defaults)
    max21000: InertialParams = field(default_factory=max21000_defaults)
    hmc5883l: InertialParams = field(default_factory=hmc5883l_defaults)
    vcnl4020: ProximityParams = field(default_factory=ProximityParams)
    tmp421: TemperatureParams = field(default_factory=TemperatureParams)
    gp2y0d340k: DigitalProximityParams = field(default_factory=DigitalProximityParams)

    def __post_init__(self) -> None:
        unknown = [n for n in self.absent if n not in CHIP_NAMES]
        if unknown:
            raise ValueError(f"sensor_module.absent: unknown chip names {unknown}; known: {list(CHIP_NAMES)}")
        bad = [i for i in self.stuck_closed if not 0 <= i < 12]
        if bad:
            raise ValueError(f"sensor_module.stuck_closed: sensor indices must be 0..11, got {bad}")
        if self.internal_bus_hz <= 0:
            raise ValueError("sensor_module.internal_bus_hz must be positive")

    @classmethod
    def from_dict(cls, data: dict[str, Any] | None) -> SensorModuleParams:
        return from_dict(cls, data or {})


def from_dict(cls: type[T], data: dict[str, Any]) -> T:
    """Build dataclass ``cls`` from a (TOML) mapping, recursing into nested dataclasses."""
    if not isinstance(data, dict):
        raise TypeError(f"{cls.__name__}: expected a table, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ValueError(f"{cls.__name__}: unknown keys {unknown}; known: {sorted(fields)}")
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        hint = hints[name]
        if dataclasses.is_dataclass(hint) and isinstance(hint, type):
            # a nested table overrides single keys of that part's own defaults
            f = fields[name]
            base = f.default_factory() if f.default_factory is not dataclasses.MISSING else hint()
            kwargs[name] = _replace_from_dict(base, value)
        elif typing.get_origin(hint) is tuple and isinstance(value, list | tuple):
            kwargs[name] = tuple(float(v) for v in value)
        elif hint is float and isinstance(value, int) and not isinstance(value, bool):
            kwargs[name] = float(value)
        else:
            kwargs[name] = value
    return cls(**kwargs)


def _replace_from_dict(base: Any, data: dict[str, Any]) -> Any:
    new = from_dict(type(base), data)
    given = {k: getattr(new, k) for k in data}
    return dataclasses.replace(base, **given)


def to_dict(obj: Any) -> dict[str, Any]:
    """The inverse of ``from_dict`` (for docs and scenario dumps)."""
    return dataclasses.asdict(obj)


