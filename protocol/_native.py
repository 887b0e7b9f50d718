"""Which build of robot-fil's modules this process runs: mypyc-compiled or pure Python.

The install compiles the hot modules (setup.py) and records a hash of each one's source in
``_native_manifest.json``. Before any of them is imported, the three packages' ``__init__``
import this module, which keeps the compiled modules only when they match their sources:

- ``ROBOT_FIL_PURE=1`` in the environment: pure Python, whatever is installed;
- no manifest (a pure install): pure Python;
- a source edited since the build: pure Python for every module, with one warning (compiled
  modules call each other directly, so one stale module cannot be mixed with fresh ones);
  ``pip install -e .`` rebuilds.

``BUILD`` is ``"compiled"`` or ``"pure"``, ``REASON`` says why; with no compiled build it
repeats what the last install wrote to ``_native_build.txt`` (setup.py), since pip hides
the build's own output.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.util
import json
import os
import sys
import warnings
from collections.abc import Mapping, Sequence
from importlib.machinery import ModuleSpec
from pathlib import Path
from types import ModuleType

PACKAGES = ("protocol", "emulator", "host")
ROOT = Path(__file__).resolve().parent.parent
MANIFEST = Path(__file__).with_name("_native_manifest.json")
BUILD_LOG = Path(__file__).with_name("_native_build.txt")


class SourceOnlyFinder(importlib.abc.MetaPathFinder):
    """Finds our submodules as .py sources, except those in ``compiled``, so that no other
    compiled extension beside them is loaded (in pure mode none; in compiled mode none
    left over from an older build that compiled more modules)."""

    def __init__(self, compiled: frozenset[str] = frozenset()) -> None:
        self.compiled = compiled

    def find_spec(self, fullname: str, path: Sequence[str] | None,
                  target: ModuleType | None = None) -> ModuleSpec | None:
        top, dot, rest = fullname.partition(".")
        if top not in PACKAGES or not dot or path is None or fullname in self.compiled:
            return None
        name = rest.rpartition(".")[2]
        for entry in path:
            package = os.path.join(entry, name, "__init__.py")
            if os.path.isfile(package):
                return importlib.util.spec_from_file_location(
                    fullname, package, submodule_search_locations=[os.path.join(entry, name)])
            module = os.path.join(entry, name + ".py")
            if os.path.isfile(module):
                return importlib.util.spec_from_file_location(fullname, module)
        return None


def class_doc(cls: type) -> str:
    """A class's docstring as written in its source: a compiled class's ``__doc__`` is not
    always kept, and the docs generators must write the same text in either build."""
    import ast

    path = ROOT.joinpath(*cls.__module__.split(".")).with_suffix(".py")
    if not path.is_file():  # not one of ours: as the class says
        return cls.__doc__ or ""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ClassDef) and node.name == cls.__name__:
            return ast.get_docstring(node) or ""
    return ""


def stale_module(modules: dict[str, str], root: Path = ROOT) -> str | None:
    """The first compiled module whose source under ``root`` no longer has its build hash."""
    for name, digest in modules.items():
        source = root.joinpath(*name.split(".")).with_suffix(".py")
        try:
            if hashlib.sha256(source.read_bytes()).hexdigest() != digest:
                return name
        except OSError:
            return name
    return None


def compiled_modules(manifest: Path = MANIFEST) -> frozenset[str]:
    try:
        return frozenset(json.loads(manifest.read_text())["modules"])
    except (OSError, ValueError, KeyError, TypeError):
        return frozenset()


def last_build(log: Path = BUILD_LOG) -> str | None:
    """What the last install said it built (setup.py), None if no install wrote it."""
    try:
        return log.read_text(encoding="utf-8").strip() or None
    except (OSError, UnicodeDecodeError):
        return None


def choose(environ: Mapping[str, str], manifest: Path = MANIFEST,
           root: Path = ROOT, log: Path = BUILD_LOG) -> tuple[str, str]:
    """(``"compiled"`` or ``"pure"``, why) for this environment and install."""
    if environ.get("ROBOT_FIL_PURE", "") not in ("", "0"):
        return "pure", "ROBOT_FIL_PURE is set"
    try:
        data = json.loads(manifest.read_text())
        modules: dict[str, str] = data["modules"]
    except (OSError, ValueError, KeyError, TypeError):
        said = last_build(log)
        if said and said.startswith("pure Python:") and "ROBOT_FIL_PURE" not in said:
            # the install tried to compile and could not: not silent, it is 4-8x slower
            warnings.warn(f"robot-fil: running pure Python: the install's compiled build did "
                          f"not succeed ({said}); `pip install -e .` again once that is fixed",
                          RuntimeWarning, stacklevel=2)
        return "pure", "no compiled build installed" + (f" (the install: {said})" if said else "")
    stale = stale_module(modules, root)
    if stale is not None:
        warnings.warn(
            f"robot-fil: {stale} changed since the compiled build; running pure Python "
            "(rebuild with `pip install -e .`)", RuntimeWarning, stacklevel=2)
        return "pure", f"{stale} changed since the compiled build"
    return "compiled", f"mypyc {data.get('mypy', '?')}, {len(modules)} modules"


BUILD, REASON = choose(os.environ)
if not any(isinstance(f, SourceOnlyFinder) for f in sys.meta_path):
    sys.meta_path.insert(0, SourceOnlyFinder(compiled_modules() if BUILD == "compiled"
                                             else frozenset()))
