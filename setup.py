"""Build hook: compile the hot modules with mypyc (docs/dev/compiled.md).

The modules compiled are exactly those pyproject.toml's ``[tool.robot-fil] compiled`` lists;
every other module is interpreted.

``ROBOT_FIL_PURE=1`` at install time builds nothing. A build that fails (no C compiler, a
mypyc error) installs the pure-Python package with a message instead of failing the
install. ``protocol/_native.py`` decides at import time whether the compiled modules are
used (the manifest written here after a successful build, the source hashes in it).

Only a command that builds touches the manifest: the metadata-only invocations pip makes
first (``egg_info``, ``dist_info``, ``--name``) leave an installed build as it is, so an
install that fails later (a dependency that cannot be built) keeps the working one. Every
build writes its outcome, compiled or pure and why, to ``protocol/_native_build.txt``:
pip hides setup.py's output, and ``protocol._native.REASON`` repeats that line.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

from setuptools import setup
from setuptools.command.build_ext import build_ext

ROOT = Path(__file__).parent
PACKAGES = ("protocol", "emulator", "host")
PYPROJECT = ROOT / "pyproject.toml"  # [tool.robot-fil] compiled: the modules mypyc compiles
MANIFEST = ROOT / "protocol" / "_native_manifest.json"
BUILD_LOG = ROOT / "protocol" / "_native_build.txt"  # the last build's outcome, one line
# pyproject's [tool.mypy] lists whole packages, which mypyc would compile too: the
# compiled set is exactly compiled_sources(), checked with the same options
# (mypycify tells options from paths by the leading dash, hence the `=` forms)
MYPY_FLAGS = [f"--config-file={os.devnull}", "--python-version=3.11", "--ignore-missing-imports",
              "--check-untyped-defs"]
# gcc optimisation level of the generated C (docs/dev/compiled.md for the trade-off)
OPT_LEVEL = os.environ.get("ROBOT_FIL_OPT", "2")
# setup.py commands that build or install: the only ones that touch the manifest (the
# others, pip's egg_info and dist_info among them, only read the metadata)
BUILDING = {"build", "build_ext", "install", "develop", "editable_wheel", "bdist_wheel",
            "bdist_egg"}


def pure_requested() -> bool:
    return os.environ.get("ROBOT_FIL_PURE", "") not in ("", "0")


class BuildListError(Exception):
    """pyproject.toml's list of compiled modules names something that cannot be compiled."""


def compiled_sources(pyproject: Path = PYPROJECT) -> list[Path]:
    """The source files of the modules ``[tool.robot-fil] compiled`` lists, in its order."""
    names = tomllib.loads(pyproject.read_text())["tool"]["robot-fil"]["compiled"]
    out = []
    for name in names:
        rel = Path(*name.split(".")).with_suffix(".py")
        if rel.parts[0] not in PACKAGES or rel.name in ("__init__.py", "_native.py"):
            # the package __init__ files and _native choose the build before anything is imported
            raise BuildListError(f"pyproject.toml lists {name}, which cannot be compiled "
                                 f"(only modules of {', '.join(PACKAGES)}; no __init__, no _native)")
        if not (pyproject.parent / rel).is_file():
            raise BuildListError(f"pyproject.toml lists {name}, which has no source ({rel})")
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


def builds(argv: list[str]) -> bool:
    """Does this invocation of setup.py build (and so replace the installed build)?"""
    return bool(BUILDING & set(argv))


def record_build(outcome: str) -> None:
    """Say what this build installed, on stderr (``pip -v`` shows it) and in BUILD_LOG."""
    print(f"robot-fil: {outcome}", file=sys.stderr)
    BUILD_LOG.write_text(outcome + "\n")


def pure_fallback(why: str) -> None:
    MANIFEST.unlink(missing_ok=True)
    record_build(f"pure Python: {why} (slower, same results; docs/dev/compiled.md)")


def build_error(e: BaseException) -> str:
    """A failed build step in one line: the program, its exit status, the file it was given
    (the whole command line of a compiler call is most of a screen). setuptools raises the
    compiler's CalledProcessError, or a CompileError made of its text."""
    for err in (e, e.__cause__, e.__context__):
        if isinstance(err, subprocess.CalledProcessError) and isinstance(err.cmd, list | tuple):
            return _step(str(err.cmd[0]), err.returncode, [str(a) for a in err.cmd])
    text = str(e).strip()
    m = re.match(r"Command '\[(.*)\]' returned non-zero exit status (-?\d+)", text)
    if m:
        args = re.findall(r"'([^']*)'", m.group(1))
        if args:
            return _step(args[0], int(m.group(2)), args)
    return text.splitlines()[0] if text else type(e).__name__


def _step(program: str, status: int, args: list[str]) -> str:
    source = next((a for a in args if a.endswith(".c")), None)
    return f"{program} exited with status {status}" + (f" on {source}" if source else "")


class BuildCompiled(build_ext):
    """build_ext that records the manifest only after every extension built, and falls
    back to the pure package when the C build fails."""

    manifest = ""

    def run(self) -> None:
        if not (self.extensions and self.manifest):
            super().run()
            return
        MANIFEST.unlink(missing_ok=True)  # extensions are about to be replaced
        try:
            super().run()
        except Exception as e:  # a missing compiler, a gcc error: the pure package still works
            pure_fallback(f"the compiled build failed ({build_error(e)})")
            self.extensions = []
            return
        MANIFEST.write_text(self.manifest)
        modules = len(json.loads(self.manifest)["modules"])
        record_build(f"compiled: {len(self.extensions)} extensions, {modules} modules")


def ext_modules(argv: list[str]) -> list[Any]:
    if not builds(argv):  # metadata only: no type check, no C code, the install untouched
        return []
    if pure_requested():
        MANIFEST.unlink(missing_ok=True)
        record_build("pure Python: ROBOT_FIL_PURE is set")
        return []
    try:
        sources = compiled_sources()
    except BuildListError as e:
        pure_fallback(str(e))
        return []
    said = io.StringIO()  # mypyc prints its errors on stdout, then exits
    try:
        from mypyc.build import mypycify

        remove_leftover_extensions(sources)
        BuildCompiled.manifest = manifest_text(sources)
        try:
            with contextlib.redirect_stdout(said):
                # multi_file: one C file per module, so build_ext's parallel jobs share the work
                return mypycify([*MYPY_FLAGS, *map(str, sources)], opt_level=OPT_LEVEL,
                                multi_file=True, group_name="robot_fil_core")
        finally:
            print(said.getvalue(), end="")
    except (Exception, SystemExit) as e:  # mypyc exits on a type error
        errors = [line for line in said.getvalue().splitlines() if ": error:" in line]
        pure_fallback(f"mypyc could not compile the sources: {'; '.join(errors) or repr(e)}")
        return []


setup(
    ext_modules=ext_modules(sys.argv[1:]),
    cmdclass={"build_ext": BuildCompiled},
    options={"build_ext": {"parallel": os.cpu_count() or 1}},
)
