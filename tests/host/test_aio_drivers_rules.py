"""The async drivers decide nothing: every rule is host.drivers.rules', which they only run.

Checked on the source: no method of ``host.aio.drivers`` but the plan runner branches or
loops, and it imports none of the modules the rules are made of.
"""

from __future__ import annotations

import ast
from pathlib import Path

import host.aio.drivers

SOURCE = Path(host.aio.drivers.__file__).read_text()
RULE_MODULES = {"host.plausibility", "host.uptime", "host.drivers.imu_seq", "host.errors"}
# the plan runner (awaits what a plan asks), the rules' state read through, and the battery
# monitor (no module rules: the sync monitor's read, inline or offloaded)
RUNNERS = {"_run", "__getattr__", "read"}


def test_no_async_driver_method_branches_or_loops_but_the_runner() -> None:
    found = []
    for node in ast.walk(ast.parse(SOURCE)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name not in RUNNERS:
            for inner in ast.walk(node):
                if isinstance(inner, (ast.If, ast.For, ast.While, ast.IfExp, ast.Try, ast.Compare)):
                    found.append(f"{node.name}:{inner.lineno}")
    assert found == []


def test_the_async_drivers_import_no_rule_module() -> None:
    imported = {n.module for n in ast.walk(ast.parse(SOURCE)) if isinstance(n, ast.ImportFrom)}
    assert imported & RULE_MODULES == set()
