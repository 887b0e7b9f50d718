"""Checks of the exchange (protocol-v1.md section 3), the counters (section 4), every command's
sizes (sections 4-6) and the ready times (section 7)."""

from __future__ import annotations

import protocol
from host.conformance.frames import a_response, hexs
from host.conformance.plans import safe_requests
from host.conformance.registry import check
from host.conformance.target import CheckSkipped, Target, expect

PAD_READ = 32  # one SMBus block: longer than every response


@check("exchange.padding", "protocol-v1 3.4")
def padding(t: Target) -> str:
    """Bytes read past the end of the response frame are 0xFF."""
    for name in ("IDENTIFY", "GET_STATUS"):
        cmd = protocol.command(name)
        got = t.answer(t.request(cmd), PAD_READ, cmd.ready_time_s)
        expect(got.ok and got.code == cmd.code, f"{name} answered {got.text()}", a_response(name))
        expect(set(got.tail) <= {0xFF}, f"{name}: after the frame {hexs(got.tail)}",
               f"{len(got.tail)} x FF")
    return f"reads of {PAD_READ} bytes: 0xFF after the frame"


@check("exchange.reread", "protocol-v1 3.5")
def reread(t: Target) -> str:
    """Every read returns the same response from its first byte until the next request, also
    after a shorter read."""
    cmd = protocol.command("GET_STATUS")
    size = cmd.response_frame_size
    first = t.answer(t.request(cmd), size, cmd.ready_time_s)
    expect(first.ok and first.code == cmd.code, first.text(), "a GET_STATUS response")
    t.read(2)  # a read that stops early
    for i in range(3):
        again = t.read(size)
        expect(again == first.raw, f"read {i + 2}: {hexs(again)}", f"{hexs(first.raw)} (the same)")
    return "4 reads, 1 of them short: the same response"


@check("exchange.probe", "protocol-v1 3.1")
def probe(t: Target) -> str:
    """A zero-length write (address probe) is acknowledged and is not a request: the held
    response and the counters stay as they were."""
    before = t.call("GET_STATUS")
    held = t.read(protocol.command("GET_STATUS").response_frame_size)
    for _ in range(3):
        expect(t.probe(), "the probe was not acknowledged", "ACK")
    again = t.read(len(held))
    expect(again == held, f"after probes the held response is {hexs(again)}", hexs(held))
    after = t.call("GET_STATUS")
    expect((after["rx_frames"], after["rx_errors"]) == ((before["rx_frames"] + 1) & 0xFFFF,
                                                        before["rx_errors"]),
           f"rx_frames/rx_errors {before['rx_frames']}/{before['rx_errors']} -> "
           f"{after['rx_frames']}/{after['rx_errors']}",
           "one more accepted request (this GET_STATUS), no error")
    return "3 probes acknowledged, nothing changed"


@check("counters.rx_frames", "protocol-v1 4")
def rx_frames(t: Target) -> str:
    """rx_frames counts accepted requests (wrapping at 2^16); reads of a response are not requests."""
    first = t.call("GET_STATUS")
    for _ in range(5):
        t.call("IDENTIFY")
        t.read(9)  # extra reads: not requests
    after = t.call("GET_STATUS")
    want = (first["rx_frames"] + 6) & 0xFFFF
    expect(after["rx_frames"] == want, f"rx_frames {first['rx_frames']} -> {after['rx_frames']}",
           f"{want} after 6 accepted requests and 5 extra reads")
    expect(after["rx_errors"] == first["rx_errors"], f"rx_errors {first['rx_errors']} -> "
           f"{after['rx_errors']}", "unchanged")
    return f"rx_frames {first['rx_frames']} -> {after['rx_frames']}"


@check("counters.rx_errors", "protocol-v1 4")
def rx_errors(t: Target) -> str:
    """rx_errors counts rejected requests, GET_ERRORS counts each kind of rejection."""
    first = t.call("GET_STATUS")
    errs = t.call("GET_ERRORS")
    bad = t.frame(0x01)
    for _ in range(3):
        t.write(bad[:-1] + bytes(((bad[-1] + 1) & 0xFF,)))
        t.clock.sleep(protocol.DEFAULT_READY_TIME_S + t.options.tolerance_s)
    after_errs = t.call("GET_ERRORS")
    after = t.call("GET_STATUS")
    want = (first["rx_errors"] + 3) & 0xFFFF
    expect(after["rx_errors"] == want, f"rx_errors {first['rx_errors']} -> {after['rx_errors']}",
           f"{want} after 3 bad checksums")
    got = after_errs["bad_checksum"] - errs["bad_checksum"]
    expect(got == 3 or after_errs["bad_checksum"] == 0xFFFF, f"bad_checksum +{got}", "+3")
    return f"rx_errors {first['rx_errors']} -> {after['rx_errors']}"


@check("status.uptime", "protocol-v1 4")
def uptime(t: Target) -> str:
    """uptime_ms advances with time, millisecond for millisecond."""
    wait_s = 0.1
    t0 = t.clock.now()
    a = t.call("GET_STATUS")
    t.clock.sleep(wait_s)
    b = t.call("GET_STATUS")
    dt_ms = (t.clock.now() - t0) * 1e3
    d = (b["uptime_ms"] - a["uptime_ms"]) & 0xFFFF_FFFF
    slack_ms = 1 + t.options.tolerance_s * 1e3
    expect(wait_s * 1e3 - slack_ms <= d <= dt_ms + slack_ms, f"+{d} ms",
           f"{wait_s * 1e3:g}..{dt_ms:.1f} ms (+-{slack_ms:g})")
    return f"+{d} ms over {dt_ms:.1f} ms"


@check("commands.response_size", "protocol-v1 4-6")
def response_size(t: Target) -> str:
    """Every command that is safe on the floor, with valid values (every boundary value of its
    fields), is accepted and answers its declared response size (NOT_ALLOWED, which a latched
    fault may cause, is noted, not failed)."""
    n = 0
    refused = []
    for cmd, values in safe_requests(t):
        got = t.answer(t.request(cmd, **values), cmd.response_frame_size + 2, cmd.ready_time_s)
        what = f"{cmd.name} {values}" if values else cmd.name
        if got.error == protocol.ErrorCode.NOT_ALLOWED and got.code == cmd.code | 0x80:
            refused.append(cmd.name)
            continue
        expect(got.ok and got.code == cmd.code, f"{what} answered {got.text()}",
               a_response(cmd.name))
        expect(len(got.data) == cmd.response_size, f"{what}: LEN {len(got.data)}",
               f"LEN {cmd.response_size}")
        n += 1
    note = f"; NOT_ALLOWED (module state): {', '.join(refused)}" if refused else ""
    return f"{n} requests answered with their declared sizes{note}"


@check("ready.answer_after", "protocol-v1 7")
def answer_after(t: Target) -> str:
    """A read started after a command's declared ready time (plus the tolerance) gets the answer,
    not BUSY."""
    n = 0
    for cmd, values in safe_requests(t):
        got = t.answer(t.request(cmd, **values), cmd.response_frame_size + 2, cmd.ready_time_s,
                       strict=True)
        expect(got.error != protocol.ErrorCode.BUSY,
               f"{cmd.name}: BUSY {(cmd.ready_time_s + t.options.tolerance_s) * 1e3:g} ms "
               "after the request",
               f"the answer after {cmd.ready_time_s * 1e3:g} ms "
               f"(+{t.options.tolerance_s * 1e3:g} ms tolerance)")
        n += 1
    return f"{n} commands answered after their ready times"


READS_BEFORE_READY = 5


@check("ready.busy_before", "protocol-v1 3.3")
def busy_before(t: Target) -> str:
    """A read whose address is acknowledged before the ready time gets BUSY (CODE | 0x80, error 5);
    the first answer comes by the ready time plus the tolerance. Observable for commands whose
    ready time is longer than a read."""
    slow = [(c, v) for c, v in safe_requests(t) if c.ready_time_s > 1e-3]
    if not slow:
        raise CheckSkipped("every command's ready time is shorter than one read")
    tol = t.options.tolerance_s
    for cmd, values in slow:
        frame = t.request(cmd, **values)
        w0 = t.clock.now()
        t.write(frame)
        w1 = t.clock.now()
        conclusive = 0
        while True:
            r0 = t.clock.now()
            got = t.parse(t.read(cmd.response_frame_size + 2))
            r1 = t.clock.now()
            if got.error == protocol.ErrorCode.BUSY:
                expect(r0 - w1 <= cmd.ready_time_s + tol,
                       f"{cmd.name}: BUSY {(r0 - w1) * 1e3:.2f} ms after the request",
                       f"the answer by {cmd.ready_time_s * 1e3:g} ms (+{tol * 1e3:g})")
                conclusive += 1
                continue
            expect(r1 - w0 >= cmd.ready_time_s - tol,
                   f"{cmd.name}: {got.text()} {(r1 - w0) * 1e3:.2f} ms after the request",
                   f"BUSY until {cmd.ready_time_s * 1e3:g} ms (-{tol * 1e3:g})")
            expect(got.ok and got.code == cmd.code, f"{cmd.name} answered {got.text()}",
                   a_response(cmd.name))
            break
        if not conclusive:
            raise CheckSkipped(f"{cmd.name}: the host read too late to see BUSY")
    return ", ".join(f"{c.name}: BUSY then the answer" for c, _ in slow)
