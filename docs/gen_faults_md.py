"""Regenerate the fault table of docs/faults.md from the fault API itself.

Usage: python docs/gen_faults_md.py [--check]
"""

from __future__ import annotations

import inspect
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

BEGIN = "<!-- BEGIN GENERATED: python docs/gen_faults_md.py -->"
END = "<!-- END GENERATED -->"
PATH = pathlib.Path(__file__).with_name("faults.md")


def table() -> str:
    from emulator import Emulator

    emu = Emulator(seed=0)
    lines = [BEGIN, "", "| fault | parameters (default) | what it does |", "|---|---|---|"]
    for name, fn in sorted(emu.faults._kinds().items()):
        sig = inspect.signature(fn)
        params = []
        for p in sig.parameters.values():
            if p.default is inspect.Parameter.empty:
                params.append(f"`{p.name}`")
            else:
                params.append(f"`{p.name}` ({p.default!r})")
        doc = " ".join((inspect.getdoc(fn) or "").split("\n\n")[0].split())
        lines.append(f"| `{name}` | {', '.join(params)} | {doc} |")
    lines += ["", END]
    return "\n".join(lines)


def render(current: str) -> str:
    head, rest = current.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return head + table() + tail


if __name__ == "__main__":
    current = PATH.read_text()
    new = render(current)
    if "--check" in sys.argv:
        sys.exit(0 if new == current else "docs/faults.md is stale: run python docs/gen_faults_md.py")
    PATH.write_text(new)
    print(f"wrote {PATH}")
