"""Checks of RESET, boot and NO_REQUEST (protocol-v1.md sections 3.6, 4, 7). They run last:
each reboots the module, which also puts back every default the earlier checks touched."""

from __future__ import annotations

from dataclasses import dataclass

import protocol
from host.conformance import frames
from host.conformance.checks_motor import FAULT_WATCHDOG, MODE_COAST, SLOW_SPEED_MM_S
from host.conformance.plans import WATCHDOG_BOOT_MS
from host.conformance.registry import check
from host.conformance.target import (
    POLL_S,
    CheckFailed,
    CheckSkipped,
    NotAcknowledged,
    Target,
    expect,
)
from protocol import BOOT_TIME_S, ErrorCode, ResetCause
from protocol.frame import NO_CODE

RESET_CAUSE_COMMAND = int(ResetCause.RESET_COMMAND)
BOOT_SLACK = 0.10  # of the boot time: the spec's boot times are nominal, a paced emulator jitters


def _wait_down(t: Target, max_s: float) -> float | None:
    """Probe until the address is not acknowledged, the last probe starting at ``max_s``; the
    time that took, None if a probe that started at ``max_s`` or later was still acknowledged.

    The verdict is the probe's start, not its end: a probe begun before the deadline may be
    answered by the module before it however late its result reaches the host (a loaded
    machine, a bus in another process). A host that left a gap longer than the module's
    boot time between two probes may have missed the whole reboot: that is inconclusive
    (skipped), not a failure of the module.
    """
    assert t.module is not None
    t0 = last = t.clock.now()
    gap = 0.0
    while True:
        started = t.clock.now()
        if not t.probe():
            return t.clock.now() - t0
        gap, last = max(gap, started - last), started
        if started - t0 >= max_s:
            if gap >= BOOT_TIME_S[t.module]:
                raise CheckSkipped(f"the host left {gap * 1e3:.0f} ms between two probes: "
                                   "it may have missed the reboot")
            return None
        t.clock.sleep(max(0.0, min(POLL_S, max_s - (t.clock.now() - t0))))


@dataclass(frozen=True)
class Reboot:
    start: float  # clock time before the RESET request: the reboot came after it
    down_s: float  # from the response read to the first NACK
    booting_s: float  # from the first NACK to the last: the module surely booted this long
    up_s: float  # from the first NACK to the first ACK again


def _reset_by_read(t: Target, attempts: int = 3) -> Reboot:
    """RESET, read its answer, wait through the reboot.

    A host that could not read within the 10 ms reboot deadline (a loaded machine) has seen the
    module do right: that try is repeated, and after ``attempts`` the check is skipped.
    """
    cmd = protocol.command("RESET")
    for _ in range(attempts):
        t0 = t.clock.now()
        try:
            got = t.answer(t.request(cmd), cmd.response_frame_size + 1, cmd.ready_time_s)
        except NotAcknowledged:
            late = t.clock.now() - t0
            if late < protocol.RESET_DELAY_S - t.options.tolerance_s:
                raise CheckFailed(f"the RESET response read was not acknowledged "
                                  f"{late * 1e3:.2f} ms after the request",
                                  "the response, then the reboot") from None
            t.wait_ack()
            continue
        expect(got.ok and got.code == cmd.code and not got.data, f"RESET answered {got.text()}",
               "an empty RESET response")
        down = _wait_down(t, protocol.RESET_DELAY_S + t.options.tolerance_s)
        if down is None:
            raise CheckFailed("still acknowledged after the RESET response was read",
                              "the module reboots once the response has been read")
        first_nack = t.clock.now()
        up = t.wait_ack()
        return Reboot(t0, down, max(0.0, t.last_nack_at - first_nack), up)
    raise CheckSkipped(f"the host did not read the RESET response within "
                       f"{protocol.RESET_DELAY_S * 1e3:g} ms in {attempts} tries")


@check("reset.after_read", "protocol-v1 4")
def reset_after_read(t: Target) -> str:
    """RESET is answered, then the module reboots once the response has been read: it stops
    acknowledging for its boot time, then reports reset_cause 4, a small uptime, and counters
    from zero."""
    assert t.module is not None
    boot_s = BOOT_TIME_S[t.module]
    rb = _reset_by_read(t)
    tol = t.options.tolerance_s
    limit_s = boot_s * (1 + BOOT_SLACK) + tol
    expect(rb.booting_s <= limit_s, f"still not acknowledging {rb.booting_s * 1e3:.1f} ms "
           "into the reboot", f"acknowledged within the {boot_s * 1e3:g} ms boot time "
           f"(+{BOOT_SLACK:.0%} +{tol * 1e3:g} ms)")
    st = t.call("GET_STATUS")
    since_ms = (t.clock.now() - rb.start) * 1e3
    expect(st["reset_cause"] == RESET_CAUSE_COMMAND, f"reset_cause {st['reset_cause']}",
           f"{RESET_CAUSE_COMMAND} (RESET command)")
    expect(st["uptime_ms"] <= since_ms + tol * 1e3, f"uptime_ms {st['uptime_ms']}",
           f"<= {since_ms:.0f} ms (the time since the RESET request)")
    expect((st["rx_frames"], st["rx_errors"]) == (1, 0),
           f"rx_frames {st['rx_frames']}, rx_errors {st['rx_errors']}",
           "1 (this GET_STATUS), 0: counters since boot")
    errs = t.call("GET_ERRORS")
    expect(not any(errs.values()), f"GET_ERRORS {errs}", "all 0 after a reboot")
    return (f"NACK {rb.down_s * 1e3:.2f} ms after the read, back after {rb.up_s * 1e3:.1f} ms, "
            "reset_cause 4")


@check("reset.deadline", "protocol-v1 4")
def reset_deadline(t: Target) -> str:
    """A RESET whose response is never read reboots the module within 10 ms of the request."""
    t.write(t.request("RESET"))
    down = _wait_down(t, protocol.RESET_DELAY_S + t.options.tolerance_s)
    if down is None:
        raise CheckFailed(f"still acknowledged {protocol.RESET_DELAY_S * 1e3:g} ms after RESET",
                          f"a reboot within {protocol.RESET_DELAY_S * 1e3:g} ms")
    t.wait_ack()
    st = t.call("GET_STATUS")
    expect(st["reset_cause"] == RESET_CAUSE_COMMAND, f"reset_cause {st['reset_cause']}",
           f"{RESET_CAUSE_COMMAND}")
    return f"rebooted {down * 1e3:.2f} ms after the request"


@check("exchange.no_request", "protocol-v1 3.6")
def no_request(t: Target) -> str:
    """A read before any request since boot returns the NO_REQUEST error response with CODE 0x80
    (framed in the module's version), padded with 0xFF."""
    _reset_by_read(t)
    raw = t.read(8)
    want = frames.error_frame(t.version, t.address, NO_CODE, ErrorCode.NO_REQUEST)
    expect(raw == want + b"\xff" * (8 - len(want)), f"first read after boot {frames.hexs(raw)}",
           f"{frames.hexs(want)} then 0xFF")
    again = t.read(8)
    expect(again == raw, f"second read {frames.hexs(again)}", frames.hexs(raw))
    return frames.hexs(want)


@check("motion.watchdog_boot_default", "protocol-v1 5", ("motor",), needs_motion=True)
def watchdog_boot_default(t: Target) -> str:
    """After boot the watchdog is 500 ms: SET_SPEED (slow) then silence beyond 500 ms coasts
    with the WATCHDOG fault."""
    _reset_by_read(t)
    tol = t.options.tolerance_s
    try:
        t.call("SET_SPEED", speeds_mm_s=[SLOW_SPEED_MM_S] * 4)
        t0 = t.clock.now()
        t.clock.sleep(WATCHDOG_BOOT_MS / 1e3 + tol + 0.001)
        quiet = t.clock.now() - t0
        st = t.call("GET_STATUS")
        expect(bool(st["faults"] & FAULT_WATCHDOG) and st["state"] == MODE_COAST,
               f"after {quiet * 1e3:.1f} ms: faults 0x{st['faults']:04X}, mode {st['state']}",
               "WATCHDOG set, mode COAST")
    finally:
        t.call("COAST")
    return f"tripped within {quiet * 1e3:.0f} ms"
