"""Fault injection: one registry of fault kinds (``FAULT_KINDS``) that the Python API
(``emu.faults.<kind>(...)``), scenario ``[[faults]]`` tables, ``--fault KIND:K=V,...``,
``robot-emu ctl fault`` and docs/faults.md all read (docs/faults.md)."""

from emulator.faults.chips import sensor_module_chips
from emulator.faults.injector import FAULT_KINDS, FaultRecord, Faults
from emulator.faults.spec import FaultError, FaultKind, FaultParam
from emulator.faults.text import (
    check_fault,
    fault_flags,
    format_fault_flag,
    format_fault_table,
    parse_fault_flag,
    parse_value,
    scenario_fault,
)

__all__ = [
    "FAULT_KINDS",
    "FaultError",
    "FaultKind",
    "FaultParam",
    "FaultRecord",
    "Faults",
    "check_fault",
    "fault_flags",
    "format_fault_flag",
    "format_fault_table",
    "parse_fault_flag",
    "parse_value",
    "scenario_fault",
    "sensor_module_chips",
]
