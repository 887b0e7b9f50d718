"""Drivers of the robot's bus devices and power switches."""

from host.drivers.base import Identity, ModuleDriver, ModuleStatus
from host.drivers.battery import BatteryMonitor, BatteryReading
from host.drivers.motor import MotorController, PidGains
from host.drivers.power import PowerControl
from host.drivers.sensors import CalibratedImu, ImuConfig, SensorModule

__all__ = [
    "BatteryMonitor",
    "BatteryReading",
    "CalibratedImu",
    "Identity",
    "ImuConfig",
    "ModuleDriver",
    "ModuleStatus",
    "MotorController",
    "PidGains",
    "PowerControl",
    "SensorModule",
]
