"""A pytest plug-in of the suite: one line per reason tests were skipped, under -q too.

Without it ``-q`` ends with "24 skipped" and no word of why (the devnode tests skip where
umockdev is missing); the line says what is skipped and the reason names what to install.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import pytest


def _reason(report: pytest.TestReport) -> str:
    longrepr: Any = report.longrepr
    reason = longrepr[2] if isinstance(longrepr, tuple) and len(longrepr) == 3 else str(longrepr)
    return str(reason).removeprefix("Skipped: ")


def pytest_terminal_summary(terminalreporter: Any) -> None:
    reasons = Counter(_reason(r) for r in terminalreporter.stats.get("skipped", []))
    for reason, n in sorted(reasons.items(), key=lambda item: (-item[1], item[0])):
        terminalreporter.write_line(f"{n} skipped: {reason}")
