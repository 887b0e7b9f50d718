"""Measurement models of the sensor module's chips: error model, noise, parameters."""

from emulator.noise import NormalPool
from emulator.sensors.inertial import InertialModel, quantise
from emulator.sensors.params import (
    CHIP_NAMES,
    DigitalProximityParams,
    HMC5883LParams,
    InertialParams,
    L3GD20Params,
    LIS3DHParams,
    MAX21000Params,
    ProximityParams,
    SensorModuleParams,
    TemperatureParams,
    hmc5883l_defaults,
    l3gd20_defaults,
    lis3dh_defaults,
    max21000_defaults,
)

__all__ = [
    "CHIP_NAMES",
    "DigitalProximityParams",
    "InertialModel",
    "HMC5883LParams",
    "InertialParams",
    "L3GD20Params",
    "LIS3DHParams",
    "MAX21000Params",
    "NormalPool",
    "ProximityParams",
    "SensorModuleParams",
    "TemperatureParams",
    "hmc5883l_defaults",
    "l3gd20_defaults",
    "lis3dh_defaults",
    "max21000_defaults",
    "quantise",
]
