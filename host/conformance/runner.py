"""Run the registered checks against the modules on one bus; every check ends with a result."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

from host.clock import Clock
from host.conformance.registry import Check, all_checks
from host.conformance.target import Bus, CheckFailed, CheckSkipped, Options, Target
from host.robot_constants import BATTERY_ADC_ADDRESS
from protocol import MODULE_ADDRESS, Module

PASS, FAIL, SKIPPED = "pass", "fail", "skipped"
FATAL = ("discovery", "adc.present")  # when these fail, the module's other checks cannot run


@dataclass(frozen=True)
class Result:
    module: str
    check: str
    section: str
    status: str
    seen: str = ""
    expected: str = ""
    duration_s: float = 0.0  # on the run's clock

    def as_dict(self) -> dict[str, Any]:
        # to the microsecond: a difference of clock readings has float noise in its last digits
        return {**asdict(self), "duration_s": round(self.duration_s, 6)}


def _target(bus: Bus, clock: Clock, module: str, options: Options) -> Target:
    if module == "adc":
        return Target(bus, clock, None, BATTERY_ADC_ADDRESS, options)
    m = Module(module)
    return Target(bus, clock, m, MODULE_ADDRESS[m], options)


def _skip_reason(c: Check, t: Target, protocol: str, options: Options) -> str | None:
    if c.needs_motion and not options.allow_motion:
        return "moves the robot: needs --allow-motion"
    if c.protocol is not None and t.module is not None:
        if protocol != "auto" and c.protocol != int(protocol):
            return f"a v{c.protocol} check (--protocol {protocol})"
        if t.version != c.protocol:
            return f"module speaks v{t.version}"
    return None


def _run_one(c: Check, t: Target) -> tuple[str, str, str]:
    try:
        return PASS, c.fn(t), ""
    except CheckSkipped as exc:
        return SKIPPED, str(exc), ""
    except CheckFailed as exc:
        return FAIL, exc.seen, exc.expected
    except OSError as exc:
        return FAIL, f"bus error: {exc}", "a working bus"


def _recover(t: Target) -> None:
    """After a failure the module may be rebooting or still busy: let the next check start from
    a module that answers, so one deviation is not reported under every later name."""
    try:
        t.wait_ack()
        if t.module is Module.MOTOR:
            t.call("COAST")
        t.call("IDENTIFY")
    except (OSError, CheckFailed):
        pass


def _stop_motors(t: Target) -> None:
    """Whatever happened, leave the motor controller coasting."""
    try:
        t.write(t.request("COAST"))
    except (OSError, CheckFailed):
        pass


def run(bus: Bus, clock: Clock, modules: Sequence[str] = ("motor", "sensor", "adc"), *,
        protocol: str = "auto", options: Options | None = None,
        on_result: Callable[[Result], None] | None = None) -> list[Result]:
    """Every check of ``modules`` in registration order; ``protocol`` is "1", "2" or "auto"."""
    options = options or Options()
    checks = all_checks()
    results: list[Result] = []
    for module in modules:
        t = _target(bus, clock, module, options)
        blocked = ""
        for c in (c for c in checks if module in c.modules):
            t0 = clock.now()
            reason = blocked or _skip_reason(c, t, protocol, options)
            if reason:
                status, seen, expected = SKIPPED, reason, ""
            else:
                status, seen, expected = _run_one(c, t)
                if status == FAIL and c.name in FATAL:
                    blocked = f"{c.name} failed"
                elif status == FAIL and t.module is not None:
                    _recover(t)
            r = Result(module, c.name, c.section, status, seen, expected, clock.now() - t0)
            results.append(r)
            if on_result is not None:
                on_result(r)
        if t.module is Module.MOTOR and not blocked:
            _stop_motors(t)
    return results


def failed(results: Sequence[Result]) -> list[Result]:
    return [r for r in results if r.status == FAIL]
