"""Build hook: compile the hot modules with mypyc (docs/dev/compiled.md).

``ROBOT_FIL_PURE=1`` at install time builds nothing. A build that fails (no C compiler, a
mypyc error) installs the pure-Python package with a message instead of failing the
install. ``protocol/_native.py`` decides at import time whether the compiled modules are
used (the manifest written here after a successful build, the source hashes in it).
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from pathlib import Path
from typing import Any

from setuptools import setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).parent
PACKAGES = ("protocol", "emulator", "host")
# Interpreted on purpose, because they are not on the hot path of a run (compiling them
# would only lengthen the build): package __init__ files (they choose the build before
# anything is imported), command lines and their option tables, the devnode (GObject
# callbacks), experiments and plots, campaigns, the conformance suite, the async
# drivers, the pytest plugin, the backends registry, the GPIO and control servers, the
# scenario (read once, before a run: its dataclasses answer unknown sections through
# __getattr__ and __dict__) and the fault registry (it builds one method per fault kind
# onto its class), the recording's worker plumbing (a subprocess and its pipes: nothing
# per message that is not C already), and the build chooser itself.
SKIP_DIRS = {"devnode", "experiments", "campaign", "scenarios", "scripts", "conformance",
             "aio", "scenario"}
SKIP_FILES = {"__init__.py", "cli.py", "pytest_plugin.py", "_native.py", "backends.py", "gpio.py",
              "control.py", "aio.py", "capture.py", "cli_params.py", "injector.py", "worker.py"}
MANIFEST = ROOT / "protocol" / "_native_manifest.json"
# pyproject's [tool.mypy] lists whole packages, which mypyc would compile too: the
# compiled set is exactly compiled_sources(), checked with the same options
# (mypycify tells options from paths by the leading dash, hence the `=` forms)
MYPY_FLAGS = [f"--config-file={os.devnull}", "--python-version=3.11", "--ignore-missing-imports",
              "--check-untyped-defs"]
# gcc optimisation level of the generated C (docs/dev/compiled.md for the trade-off)
OPT_LEVEL = os.environ.get("ROBOT_FIL_OPT", "2")
# setup.py commands that only need the metadata: no type check, no C code
METADATA_ONLY = {"egg_info", "dist_info", "sdist", "--name", "--version"}


def pure_requested() -> bool:
    return os.environ.get("ROBOT_FIL_PURE", "") not in ("", "0")


def compiled_sources() -> list[Path]:
    out = []
    for pkg in PACKAGES:
        for p in sorted((ROOT / pkg).rglob("*.py")):
            rel = p.relative_to(ROOT)
            if set(rel.parts[:-1]) & SKIP_DIRS or rel.name in SKIP_FILES:
                continue
            out.append(rel)
    return out


def remove_leftover_extensions(sources: list[Path]) -> None:
    """Extensions of modules an older build compiled and this one does not."""
    keep = {p.with_suffix("") for p in sources}
    for pkg in PACKAGES:
        for so in (ROOT / pkg).rglob("*.so"):
            rel = so.relative_to(ROOT)
            if rel.parent / rel.name.split(".")[0] not in keep:
                so.unlink()


def manifest_text(sources: list[Path]) -> str:
    import mypy.version

    modules = {
        ".".join(p.with_suffix("").parts): hashlib.sha256((ROOT / p).read_bytes()).hexdigest()
        for p in sources
    }
    return json.dumps({"mypy": mypy.version.__version__, "opt_level": OPT_LEVEL,
                       "modules": modules}, indent=1, sort_keys=True) + "\n"


def pure_fallback(why: str) -> None:
    MANIFEST.unlink(missing_ok=True)
    print(f"robot-fil: {why}; installing pure Python (slower, same results; "
          "docs/dev/compiled.md)", file=sys.stderr)


class BuildCompiled(build_ext):
    """build_ext that records the manifest only after every extension built, and falls
    back to the pure package when the C build fails."""

    manifest = ""

    def run(self) -> None:
        try:
            super().run()
        except Exception as e:  # a missing compiler, a gcc error: the pure package still works
            pure_fallback(f"the compiled build failed ({e})")
            self.extensions = []
            return
        if self.extensions and self.manifest:
            MANIFEST.write_text(self.manifest)


def ext_modules() -> list[Any]:
    MANIFEST.unlink(missing_ok=True)  # the build about to run, or none, replaces the old one
    if pure_requested():
        print("robot-fil: ROBOT_FIL_PURE is set; installing pure Python", file=sys.stderr)
        return []
    if METADATA_ONLY & set(sys.argv[1:]):
        return []
    try:
        from mypyc.build import mypycify

        sources = compiled_sources()
        remove_leftover_extensions(sources)
        BuildCompiled.manifest = manifest_text(sources)
        # multi_file: one C file per module, so build_ext's parallel jobs share the work
        return mypycify([*MYPY_FLAGS, *map(str, sources)], opt_level=OPT_LEVEL,
                        multi_file=True, group_name="robot_fil_core")
    except (Exception, SystemExit) as e:  # mypyc exits on a type error
        pure_fallback(f"mypyc could not compile the sources ({e!r})")
        return []


setup(
    ext_modules=ext_modules(),
    cmdclass={"build_ext": BuildCompiled},
    options={"build_ext": {"parallel": os.cpu_count() or 1}},
)
