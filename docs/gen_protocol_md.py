"""Regenerate the command tables of docs/protocol.md from protocol.COMMANDS.

Usage: python docs/gen_protocol_md.py   (rewrites the part between the markers)
"""

from __future__ import annotations

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import protocol  # noqa: E402
from protocol import Command, Field, Module  # noqa: E402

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
        if f.unit:
            extra.append(f.unit)
        if f.doc:
            extra.append(f.doc)
        if extra:
            text += " (" + "; ".join(extra) + ")"
        parts.append(text)
    return "<br>".join(parts)


def _ready(cmd: Command) -> str:
    us = cmd.ready_time_s * 1e6
    return f"{us / 1000:g} ms" if us >= 1000 else f"{us:g} us"


def tables() -> str:
    lines = [BEGIN, ""]
    groups = [
        ("Commands of both modules", lambda c: c.modules == frozenset(Module)),
        ("Motor controller (0x10)", lambda c: c.modules == frozenset({Module.MOTOR})),
        ("Sensor module (0x11)", lambda c: c.modules == frozenset({Module.SENSOR})),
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
    lines += ["### Error codes", "", "| error | value |", "|---|---|"]
    lines += [f"| {e.name} | 0x{e.value:02X} |" for e in protocol.ErrorCode]
    lines += ["", END]
    return "\n".join(lines)


def render(current: str) -> str:
    if BEGIN not in current or END not in current:
        raise SystemExit(f"{PATH}: markers missing")
    head, rest = current.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + tables() + tail


if __name__ == "__main__":
    PATH.write_text(render(PATH.read_text()))
    print(f"wrote {PATH}")
