"""Regenerate the tables of docs/protocol.md from protocol.COMMANDS and the value enums.

Usage: python docs/gen_protocol_md.py   (rewrites the part between the markers)
"""

from __future__ import annotations

import pathlib
import sys
from enum import IntFlag

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import protocol  # noqa: E402
from protocol import Command, Field, Module  # noqa: E402
from protocol._native import class_doc  # noqa: E402
from protocol.fields import EnumType  # noqa: E402

BEGIN = "<!-- BEGIN GENERATED: python docs/gen_protocol_md.py -->"
END = "<!-- END GENERATED -->"
PATH = pathlib.Path(__file__).with_name("protocol.md")


def _fields(fields: tuple[Field, ...]) -> str:
    if not fields:
        return "none"
    parts = []
    for f in fields:
        text = f"`{f.name}` {f.type_text()}"
        extra = []
        if f.choices is not None or f.lo is not None or f.hi is not None:
            extra.append(f.allowed_text())
        if f.enum is not None:
            extra.append(_enum_ref(f))
        if f.unit:
            extra.append(f.unit)
        if f.doc:
            extra.append(f.doc)
        if extra:
            text += " (" + "; ".join(extra) + ")"
        parts.append(text)
    return "<br>".join(parts)


def _enum_ref(f: Field) -> str:
    return "; ".join(f"{m.value + ': ' if m else ''}`{e.__name__}`" for m, e in f.enums())


def _enum_table(e: EnumType) -> list[str]:
    users = [f"{c.name}.{f.name}" for c in protocol.COMMANDS for f in (*c.request, *c.response)
             if any(x is e for _, x in f.enums())]
    doc = class_doc(e).strip().splitlines()[0].replace("``", "`")
    lines = [f"#### `{e.__name__}`", "", f"{doc} Used by {', '.join(users)}.", ""]
    if issubclass(e, IntFlag):
        lines += ["| bit | mask | name |", "|---|---|---|"]
        lines += [f"| {int(m).bit_length() - 1} | 0x{int(m):X} | {m.name} |" for m in e]
    else:
        lines += ["| value | name |", "|---|---|"]
        lines += [f"| {int(m)} (0x{int(m):02X}) | {m.name} |" for m in e]
    return lines + [""]


def _ready(cmd: Command) -> str:
    us = cmd.ready_time_s * 1e6
    return f"{us / 1000:g} ms" if us >= 1000 else f"{us:g} us"


def tables() -> str:
    lines = [BEGIN, ""]
    groups = [
        ("Commands of both modules", lambda c: c.modules == frozenset(Module)),
        (f"Motor controller (0x{protocol.MOTOR_ADDRESS:02X})",
         lambda c: c.modules == frozenset({Module.MOTOR})),
        (f"Sensor module (0x{protocol.SENSOR_ADDRESS:02X})",
         lambda c: c.modules == frozenset({Module.SENSOR})),
    ]
    for title, pick in groups:
        lines += [f"### {title}", ""]
        lines += ["| code | name | request DATA | response DATA | frame bytes req/resp | ready |"]
        lines += ["|---|---|---|---|---|---|"]
        for c in protocol.COMMANDS:
            if pick(c):
                lines.append(
                    f"| 0x{c.code:02X} | {c.name} | {_fields(c.request)} | {_fields(c.response)}"
                    f"{' - ' + c.doc if c.doc else ''} | {c.request_frame_size}/"
                    f"{c.response_frame_size} | {_ready(c)} |"
                )
        lines.append("")
    lines += ["### Values of the fields", ""]
    for e in protocol.value_enums():
        lines += _enum_table(e)
    lines += [
        "| constant | value |", "|---|---|",
        f"| module addresses | motor controller 0x{protocol.MOTOR_ADDRESS:02X}, sensor module "
        f"0x{protocol.SENSOR_ADDRESS:02X}, battery ADC 0x{protocol.BATTERY_ADC_ADDRESS:02X} |",
        f"| SET_SPEED range | -{protocol.MAX_SPEED_MM_S}..{protocol.MAX_SPEED_MM_S} mm/s |",
        f"| SET_DUTY range | -{protocol.MAX_DUTY_PERMILLE}..{protocol.MAX_DUTY_PERMILLE} per mille |",
        f"| SET_PID all wheels | 0x{protocol.ALL_WHEELS:02X} |",
        f"| absent temperature | {protocol.TEMPERATURE_ABSENT} (0x{protocol.TEMPERATURE_ABSENT & 0xFFFF:04X}) |",
        f"| magnetometer overflow | {protocol.MAG_OVERFLOW} |",
        "",
    ]
    lines += ["### Error codes", "", "| error | value |", "|---|---|"]
    lines += [f"| {e.name} | 0x{e.value:02X} |" for e in protocol.ErrorCode]
    lines += ["", *v2_examples(), END]
    return "\n".join(lines)


def _hex(raw: bytes) -> str:
    return "`" + " ".join(f"{b:02X}" for b in raw) + "`"


def v2_examples() -> list[str]:
    """Worked version 2 frames, computed by protocol/ (protocol-v2.md sections 1-3)."""
    from protocol.crc import address_byte, crc8_smbus

    lines = ["### Version 2 frames, worked", "",
             f"CRC-8/SMBUS check value: CRC of ASCII `123456789` = "
             f"0x{crc8_smbus(b'123456789'):02X}. Each CHK below covers the address byte first.", "",
             "| module | frame | CRC over | v2 frame | v1 frame |", "|---|---|---|---|---|"]
    ident = protocol.command("IDENTIFY")
    for module in Module:
        addr = protocol.MODULE_ADDRESS[module]
        v1, v2 = protocol.framing(1, addr), protocol.framing(2, addr)
        answer = {"module": protocol.MODULE_ID[module], "protocol": 2, "fw_major": 1,
                  "fw_minor": 0, "capabilities": v2.capabilities}
        rows = [
            ("IDENTIFY request", False, protocol.request(ident, check=v2.request),
             protocol.request(ident, check=v1.request)),
            ("GET_STATUS request", False, protocol.request("GET_STATUS", check=v2.request),
             protocol.request("GET_STATUS", check=v1.request)),
            ("IDENTIFY response (fw 1.0)", True, protocol.response(ident, check=v2.response, **answer),
             protocol.response(ident, check=v1.response, **answer)),
            ("BAD_CHECKSUM answer to GET_STATUS", True,
             protocol.error_response(0x02, protocol.ErrorCode.BAD_CHECKSUM, v2.response),
             protocol.error_response(0x02, protocol.ErrorCode.BAD_CHECKSUM, v1.response)),
            ("NO_REQUEST", True, v2.no_request, v1.no_request),
        ]
        for what, read, f2, f1 in rows:
            over = bytes((address_byte(addr, read),)) + f2[:-1]
            lines.append(f"| {module.title} 0x{addr:02X} | {what} | {_hex(over)} | {_hex(f2)} | {_hex(f1)} |")
    lines += ["", "Discovery: a version 2 module answers the version 1 IDENTIFY request (last column, "
              "first row) with the version 1 IDENTIFY response (last column, third row).", ""]
    return lines


DEFENCE_BEGIN = "<!-- BEGIN GENERATED: python docs/gen_protocol_md.py (defence in depth) -->"


def _base(field_bit: str) -> str:
    return field_bit.split(" bit ")[0]


def _groups(name: str) -> list[tuple[str, str, str, int]]:
    """(field, field, caught by, pairs) of ``name``'s CRC-blind pairs, in wire order."""
    from host.link.crc_blind import blind_pairs

    out: dict[tuple[str, str, str], int] = {}
    for p in blind_pairs(name):
        key = (_base(p.fields[0]), _base(p.fields[1]), p.caught_by)
        out[key] = out.get(key, 0) + 1
    return [(*k, n) for k, n in out.items()]


def _popcount_blind_identify() -> tuple[int, int]:
    """(changed answers the popcount passes, all 2-bit errors) of the motor's v1 IDENTIFY answer."""
    import itertools

    from host.link.crc_blind import flip

    answer = {"module": protocol.MODULE_ID[Module.MOTOR], "protocol": 2, "fw_major": 1,
              "fw_minor": 0, "capabilities": int(protocol.Capability.CRC8)}
    frame = protocol.response("IDENTIFY", **answer)
    pairs = list(itertools.combinations(range(len(frame) * 8), 2))
    blind = 0
    for pair in pairs:
        try:
            blind += protocol.parse_response("IDENTIFY", flip(frame, pair)) != answer
        except protocol.FrameError:
            pass
    return blind, len(pairs)


def v2_defence() -> str:
    """docs/protocol.md's v2 defence in depth part, from host.link.crc_blind and host.plausibility."""
    from host.link.crc_blind import CONFIRM, ORDER, STRUCTURE, confirm_prefix_len
    from host.plausibility import MAX_PLAUSIBLE_WHEEL_SPEED_MM_S
    from host.robot_constants import MM_PER_COUNT
    from host.uptime import UPTIME_RATE_TOLERANCE, UPTIME_SLACK_MS

    longest_request = max(c.request_frame_size for c in protocol.COMMANDS)
    lines = [DEFENCE_BEGIN, "",
             f"CRC-8/SMBUS's polynomial has order {ORDER}: two flipped bits pass the check exactly "
             f"when they are a multiple of {ORDER} bits apart. The address byte is in the CRC but "
             "never on the wire, so only responses of more than 15 wire bytes have such pairs. "
             f"Requests are at most {longest_request} bytes: every 2-bit error in a request is "
             "BAD_CHECKSUM, no corrupted request is executed.", "",
             "| response (wire bytes, undetectable 2-bit errors) | fields of the two bits | errors "
             "| caught by |", "|---|---|---|---|"]
    names = [c.name for c in protocol.COMMANDS if _groups(c.name)]
    for name in names:
        groups = _groups(name)
        head = (f"{name} ({protocol.command(name).response_frame_size}, "
                f"{sum(g[3] for g in groups)})")
        for i, (a, b, by, n) in enumerate(groups):
            lines.append(f"| {head if i == 0 else ''} | `{a}` x `{b}` | {n} | {by} |")
    ts_bit = UPTIME_SLACK_MS.bit_length()  # the first timestamp bit beyond the slack
    c0_bit = min(int(p.split(" bit ")[1]) for p in _counts0_bits())
    blind, all_pairs = _popcount_blind_identify()
    enc = confirm_prefix_len("GET_ENCODERS")
    lines += [
        "",
        f"- **{STRUCTURE}**: a CODE or LEN bit flipped; `parse_response` refuses the frame (another "
        "CODE, a LEN that is not the command's, an error frame of the wrong size) and the link "
        "re-reads.",
        f"- **{CONFIRM}** (`host/link/confirm.py`): the first bit of every other pair lies in the "
        "response's first "
        + ", ".join(f"{confirm_prefix_len(n)} bytes ({n})" for n in names if confirm_prefix_len(n))
        + ". The link reads that prefix again (a read returns the same response until the next "
        "request) and takes the answer only when it is the same; otherwise it reads whole "
        "responses until two agree on the prefix, and the answer they agree on is taken. A true "
        f"answer is never refused. Cost at 100 kHz: {1 + 9 + 9 * enc + 1} bit times "
        f"({(11 + 9 * enc) / 100:.2f} ms) per GET_ENCODERS, version 2 only.",
        "- **plausibility** (`host/plausibility.py`, both motor drivers): GET_ENCODERS' timestamp "
        f"must advance with the host's clock (within {UPTIME_RATE_TOLERANCE:.0%} and "
        f"{UPTIME_SLACK_MS} ms: one control period of latch delay plus the read) and no count "
        f"may move faster than {MAX_PLAUSIBLE_WHEEL_SPEED_MM_S} mm/s. Without the confirm read "
        f"it would still refuse every flip of timestamp bit {ts_bit} or above "
        f"(>= {1 << ts_bit} ms) and of counts[0] bit {c0_bit} or above "
        f"(>= {(1 << c0_bit) * MM_PER_COUNT / 1000:.0f} m of wheel travel); timestamp bits "
        f"0-{ts_bit - 1} with counts[3] bits 1-{ts_bit} (<= {1 << (ts_bit - 1)} ms, "
        f"<= {1 << ts_bit} counts = {(1 << ts_bit) * MM_PER_COUNT:.1f} mm) look like true data, "
        "which is why the confirm read exists.",
        "- **discovery** (`host/link/discovery.py`): the version 1 IDENTIFY answer is guarded by "
        f"the popcount only, which passes {blind} of the {all_pairs} 2-bit errors of the motor "
        "controller's answer with changed fields. The host takes it only when a second exchange "
        "returns the same answer (two identical corruptions do not happen), and never one whose "
        "`protocol` and CRC8 capability contradict each other.",
        "",
        "A refused answer is read again, counted (`unconfirmed`, `implausible_rejected`) and "
        "reported to the link's `on_rejected` listeners; it is never used.", "", END]
    return "\n".join(lines)


def _counts0_bits() -> list[str]:
    from host.link.crc_blind import blind_pairs

    return [p.fields[0] for p in blind_pairs("GET_ENCODERS") if p.fields[0].startswith("counts[0]")]


def render(current: str) -> str:
    if BEGIN not in current or END not in current or DEFENCE_BEGIN not in current:
        raise SystemExit(f"{PATH}: markers missing")
    head, rest = current.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    before, block = head.split(DEFENCE_BEGIN, 1)
    _, after = block.split(END, 1)
    return before + v2_defence() + after + BEGIN + tables()[len(BEGIN):] + tail


if __name__ == "__main__":
    PATH.write_text(render(PATH.read_text()))
    print(f"wrote {PATH}")
