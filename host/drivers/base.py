"""``ModuleDriver``: the blocking driver of a module's rules (``host.drivers.rules``).

It runs the rules' plans over a ``ProtocolClient`` and its clock (``_run``) and gives
the commands of both modules as methods. Reboot detection, reconfiguration and every
other rule are the rules'; the driver holds them as ``rules``.
"""

from __future__ import annotations

from collections.abc import Callable
from enum import IntFlag
from typing import Any, ClassVar

from host.clock import Clock
from host.drivers.rules import CALL, ModuleRules, Plan, T
from host.drivers.values import Identity as Identity
from host.drivers.values import ModuleStatus as ModuleStatus
from host.link import NoAcknowledge, ProtocolClient
from host.uptime import UPTIME_RATE_TOLERANCE as UPTIME_RATE_TOLERANCE
from host.uptime import UPTIME_SLACK_MS as UPTIME_SLACK_MS
from host.uptime import UPTIME_WRAP_MS as UPTIME_WRAP_MS
from host.uptime import uptime_floor_ms as uptime_floor_ms
from host.uptime import uptime_went_back as uptime_went_back
from protocol import flag_names


class ModuleDriver:
    EXPECTED_MODULE_ID: ClassVar[int] = 0
    FAULTS: ClassVar[type[IntFlag] | None] = None  # the module's GET_STATUS fault bits

    def __init__(self, client: ProtocolClient, rules: ModuleRules | None = None) -> None:
        self.client = client
        self.rules = rules or ModuleRules(client.address, client.note_rejected)

    def _run(self, plan: Plan[T]) -> T:
        """Do what the rules' ``plan`` asks, blocking; its value."""
        client = self.client
        result: Any = None
        error: Exception | None = None
        try:
            while True:
                if error is None:
                    action, arg = plan.send(result)
                else:  # the rules decide what an error means
                    action, arg = plan.throw(error)
                    error = None
                if action == CALL:
                    try:
                        result = client.ask(arg[0], arg[1])
                    except Exception as exc:
                        error = exc
                else:
                    result = client.clock.now()
        except StopIteration as stop:
            value: T = stop.value
            return value

    @property
    def clock(self) -> Clock:
        return self.client.clock

    @property
    def epoch(self) -> int:
        """The module's boot count since ``start`` (odometry's counts of an older one are void)."""
        return self.rules.epoch

    @property
    def reboots(self) -> int:
        return self.rules.reboots

    @property
    def implausible(self) -> int:
        """Readings that passed the link but no robot could produce: read again."""
        return self.rules.implausible

    @property
    def on_reboot(self) -> list[Callable[[ModuleRules], None]]:
        """Called with the rules (``epoch``, ``reboots``) after a reboot was recovered."""
        return self.rules.on_reboot

    def call(self, name: str, **fields: Any) -> dict[str, Any]:
        """One command, its answer's fields by name (a reboot the answer shows is recovered)."""
        return self._run(self.rules.call_fields(name, fields))

    def ask(self, name: str, **fields: Any) -> Any:
        """One command, its named answer (``protocol.answers``)."""
        if self.rules.quiet():
            return self._ask_quiet(name, fields)
        return self._run(self.rules.call(name, fields))

    # The reads of every tick (``ask``, ``SensorModule.imu_sample``, ``MotorController.encoders``)
    # make a plan's usual path without its generators when the rules say it applies: a plan
    # costs ~7-10 k instructions a call in the compiled build (its generators and the
    # StopIteration of each; 6 % of the default mission's). The async drivers always run
    # the plans; tests/host/test_driver_rules.py checks the two forms agree.
    def _ask_quiet(self, name: str, fields: dict[str, Any]) -> Any:
        """The ``call`` plan when ``rules.quiet()``: the call, a NACK told to the rules."""
        try:
            return self.client.ask(name, fields)
        except NoAcknowledge:
            self.rules.nacked()
            raise

    # -- commands of both modules ---------------------------------------------------
    def identify(self) -> Identity:
        return self._run(self.rules.identify())

    def status(self) -> ModuleStatus:
        return self._run(self.rules.status())

    def errors(self) -> dict[str, int]:
        return self.call("GET_ERRORS")

    def reset(self) -> None:
        """RESET: the module reboots after this answer; the next status() sees it."""
        self._run(self.rules.reset())

    def fault_names(self, faults: int) -> list[str]:
        return flag_names(self.FAULTS, faults) if self.FAULTS is not None else []

    def observe_uptime(self, uptime_ms: int) -> None:
        """A timestamp the module returned; one going backwards triggers a status check."""
        self._run(self.rules.observe_uptime(uptime_ms))

    def check_reboot(self) -> bool:
        return self._run(self.rules.check_reboot())

    def start(self) -> Identity:
        """Identify, take the status baseline and configure the module."""
        return self._run(self.rules.start())

    def initialise(self) -> None:
        """Put the module's configuration in place (after start and after every reboot)."""
        self._run(self.rules.initialise())
