"""Write docs/scenario.md from the scenario dataclasses: ``python docs/gen_scenario_md.py``.

``--check`` exits 1 (and writes nothing) when the file is stale.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from emulator.scenario import scenario_markdown  # noqa: E402

TARGET = ROOT / "docs" / "scenario.md"


def main(argv: list[str]) -> int:
    text = scenario_markdown()
    if "--check" in argv:
        current = TARGET.read_text(encoding="utf-8") if TARGET.exists() else ""
        if current != text:
            print(f"{TARGET} is stale: run python docs/gen_scenario_md.py", file=sys.stderr)
            return 1
        return 0
    TARGET.write_text(text, encoding="utf-8")
    print(f"wrote {TARGET}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
