"""Common part of the two protocol modules: identity, status, and reboot detection.

A module that reboots loses its configuration (gains, watchdog, IMU config).
The driver notices a reboot when GET_STATUS shows ``uptime_ms`` behind what
the module must have reached by now - the last uptime seen plus the host time
since, less a tolerance (allowing for the 2^32 wrap) - or a different
``reset_cause`` (protocol-v1.md section 4). Comparing with the expected uptime,
not only the last one seen, catches every reboot, also a second one whose
uptime has already passed the previous reading. It checks after any NACK, when
a timestamp the module returns goes backwards, and whenever asked. On a
reboot it bumps ``epoch`` (so odometry knows old counts are void), runs
``initialise()`` again and then the ``on_reboot`` hooks.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import IntFlag
from typing import Any, ClassVar

from host.clock import Clock
from host.errors import WrongModule
from host.link import NoAcknowledge, ProtocolClient
from host.uptime import UPTIME_RATE_TOLERANCE as UPTIME_RATE_TOLERANCE
from host.uptime import UPTIME_SLACK_MS as UPTIME_SLACK_MS
from host.uptime import UPTIME_WRAP_MS as UPTIME_WRAP_MS
from host.uptime import uptime_floor_ms as uptime_floor_ms
from host.uptime import uptime_went_back as uptime_went_back
from protocol import ModuleId, ResetCause, flag_names


@dataclass(frozen=True)
class ModuleStatus:
    uptime_ms: int
    reset_cause: int
    state: int
    faults: int
    rx_frames: int
    rx_errors: int

    @property
    def reset_cause_name(self) -> str:
        try:
            return ResetCause(self.reset_cause).text
        except ValueError:
            return f"unknown ({self.reset_cause})"


@dataclass(frozen=True)
class Identity:
    module: int
    protocol: int
    fw_major: int
    fw_minor: int
    capabilities: int

    @property
    def module_name(self) -> str:
        try:
            return ModuleId(self.module).module.title
        except ValueError:
            return f"unknown module 0x{self.module:02X}"


class ModuleDriver:
    EXPECTED_MODULE_ID: ClassVar[int] = 0
    FAULTS: ClassVar[type[IntFlag] | None] = None  # the module's GET_STATUS fault bits

    def __init__(self, client: ProtocolClient) -> None:
        self.client = client
        self.epoch = 0
        self.reboots = 0
        self.implausible = 0  # readings that passed the link but no robot could produce: read again
        self.on_reboot: list[Callable[[ModuleDriver], None]] = []
        self._last_status: ModuleStatus | None = None
        self._last_uptime_ms: int | None = None
        self._last_uptime_t = 0.0
        self._suspect = False

    @property
    def clock(self) -> Clock:
        return self.client.clock

    def call(self, name: str, **fields: Any) -> dict[str, Any]:
        r: dict[str, Any] = self._call(name, fields, False)
        return r

    def call_values(self, name: str, **fields: Any) -> tuple[Any, ...]:
        """``call`` with the response as its values in the packed order, arrays spread out
        (``ProtocolClient.call_values``): the reads of every tick build no dict."""
        r: tuple[Any, ...] = self._call(name, fields, True)
        return r

    def _call(self, name: str, fields: dict[str, Any], values: bool) -> Any:
        try:
            client = self.client
            r = client.call_values(name, fields) if values else client.call_fields(name, fields)
        except NoAcknowledge:
            self._suspect = True
            raise
        # after a NACK or a RESET the module may have rebooted: the next answer other than
        # GET_STATUS's (the check itself) has it checked
        if self._suspect and name != "GET_STATUS":
            self._suspect = False
            self.check_reboot()
        return r

    # -- commands of both modules ---------------------------------------------------
    def identify(self) -> Identity:
        return Identity(**self.call("IDENTIFY"))

    def _uptime_floor_ms(self) -> int | None:
        return uptime_floor_ms(self._last_uptime_ms, self._last_uptime_t, self.clock.now())

    def _remember_uptime(self, uptime_ms: int) -> None:
        self._last_uptime_ms = uptime_ms
        self._last_uptime_t = self.clock.now()

    def status(self) -> ModuleStatus:
        st = ModuleStatus(**self.call("GET_STATUS"))
        floor = self._uptime_floor_ms()
        rebooted = self._last_status is not None and (
            st.reset_cause != self._last_status.reset_cause
            or (floor is not None and uptime_went_back(st.uptime_ms, floor))
        )
        self._last_status = st
        self._remember_uptime(st.uptime_ms)
        self._suspect = False
        if rebooted:
            self._rebooted()
        return st

    def errors(self) -> dict[str, int]:
        return self.call("GET_ERRORS")

    def reset(self) -> None:
        """RESET: the module reboots after this answer; the next status() sees it."""
        self.call("RESET")
        self._suspect = True

    def fault_names(self, faults: int) -> list[str]:
        return flag_names(self.FAULTS, faults) if self.FAULTS is not None else []

    # -- reboot handling -------------------------------------------------------------
    def observe_uptime(self, uptime_ms: int) -> None:
        """A timestamp the module returned; one going backwards triggers a status check."""
        floor = self._uptime_floor_ms()
        if floor is not None and uptime_went_back(uptime_ms, floor):
            self.check_reboot()
        else:
            self._remember_uptime(uptime_ms)

    def check_reboot(self) -> bool:
        before = self.reboots
        self.status()
        return self.reboots != before

    def _rebooted(self) -> None:
        self.epoch += 1
        self.reboots += 1
        self.initialise()
        for hook in list(self.on_reboot):
            hook(self)

    def start(self) -> Identity:
        """Identify, take the status baseline and configure the module."""
        ident = self.identify()
        if self.EXPECTED_MODULE_ID and ident.module != self.EXPECTED_MODULE_ID:
            raise WrongModule(self.client.address, ident.module_name, self.EXPECTED_MODULE_ID)
        self.status()
        self.initialise()
        return ident

    def initialise(self) -> None:
        """Put the module's configuration in place (after start and after every reboot)."""
