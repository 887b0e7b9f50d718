"""Every module of protocol/, emulator/ and host/ imports first, in a fresh interpreter.

A user's script starts with any of our modules (``import host.plausibility`` failed once:
host.plausibility -> host.drivers -> host.drivers.motor -> ``from host.plausibility import``
of the half-run module). ``tests/import_graph.py`` says why recording the import graph
once and importing only the modules on its cycles first is the same check as one fresh
interpreter per module, at a fraction of the time.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GRAPH = Path(__file__).resolve().parent / "import_graph.py"
PACKAGES = ["protocol", "emulator", "host"]


def import_first_failures(root: Path, packages: list[str]) -> tuple[dict[str, str], dict[str, object]]:
    """{module: the error of importing it first, in a fresh interpreter}, and the graph."""
    env = {**os.environ, "ROBOT_FIL_PURE": "1"}  # compiled modules run no Python frames to record
    # no timeouts of their own: the tests' pytest-timeout stops a hang, however slow the machine
    run = subprocess.run([sys.executable, str(GRAPH), str(root), *packages], cwd=root, env=env,
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    graph = json.loads(run.stdout)
    failures: dict[str, str] = dict(graph["failures"])
    for module in sorted({m for cycle in graph["cycles"] for m in cycle}):
        first = subprocess.run([sys.executable, "-c", f"import {module}"], cwd=root,
                               capture_output=True, text=True)
        if first.returncode:
            failures[module] = first.stderr  # the whole traceback, as the user would see it
    return failures, graph


@pytest.mark.timeout(300)
def test_every_module_imports_first_in_a_fresh_interpreter() -> None:
    failures, graph = import_first_failures(ROOT, PACKAGES)
    assert failures == {}, "\n".join(f"{m}: {e}" for m, e in failures.items())
    modules = graph["modules"]
    assert isinstance(modules, list)
    # the graph covers every module, each package's imports included
    assert {"host.plausibility", "host.drivers.motor", "host.link", "protocol",
            "emulator.campaign.jobs", "emulator.experiments.procedures"} <= set(modules)
    edges = graph["edges"]
    assert isinstance(edges, dict)
    assert "host.uptime" in edges["host.plausibility"]


# a package with the cycle host.plausibility had, and with imports that are no cycle
CYCLE = {
    "pkgx/__init__.py": "",
    "pkgx/plaus.py": "from pkgx.drivers.base import SLACK\nRETRIES = 3\n",
    "pkgx/drivers/__init__.py": "from pkgx.drivers.base import Driver\nfrom pkgx.drivers.motor import Motor\n",
    "pkgx/drivers/base.py": "SLACK = 100\nclass Driver: ...\n",
    "pkgx/drivers/motor.py": "from pkgx.plaus import RETRIES\nclass Motor: ...\n",
    # a submodule read from its own half-run package, and an import a function makes for
    # the module body that calls it: no cycle
    "pkgy/__init__.py": "from pkgy.a import A\n",
    "pkgy/a.py": "from pkgy import b\nA = b.load()\n",
    "pkgy/b.py": "def load():\n    import pkgy.c\n    return pkgy.c.C\n",
    "pkgy/c.py": "C = 1\n",
}


@pytest.mark.timeout(120)
def test_a_module_that_fails_imported_first_is_found(tmp_path: Path) -> None:
    for name, text in CYCLE.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    failures, graph = import_first_failures(tmp_path, ["pkgx", "pkgy"])
    assert graph["cycles"] == [["pkgx.drivers", "pkgx.drivers.motor", "pkgx.plaus"]]
    assert set(failures) == {"pkgx.plaus"}  # imported after pkgx.drivers, it works
    assert "partially initialized module 'pkgx.plaus'" in failures["pkgx.plaus"]
    edges = graph["edges"]
    assert isinstance(edges, dict)
    assert edges["pkgy.a"] == ["pkgy.b", "pkgy.c"]  # b's import of c runs for a's body
