"""The import-time graph of our packages, as the interpreter runs it (tests/test_imports.py).

Run as ``python tests/import_graph.py ROOT PACKAGE...``: imports every module of the
packages under ``ROOT`` in one interpreter and prints, as JSON, the modules, the ones that
failed, and the edges "module A's body started module B's import" (or read B's names).

Why a graph and not one fresh interpreter per module: a module that fails when imported
first (an ImportError "partially initialized module", an AttributeError of a module being
imported) read a name from a module whose body was still running, further up the chain of
imports that module started. So it sits on a cycle of these edges, and a module on no
cycle imports first as well as in any order. A fresh interpreter per module costs about
0.3 s each (180 modules, pure); this run costs one import of everything, and the test
imports only the modules on a cycle first, each in a fresh interpreter.

Edges, recorded by a wrapper of ``__import__`` (and ``importlib.import_module``) and given
to the innermost module body running (so an import inside a function that a module body
calls is that body's):

- ``import a.b`` / ``from a.b import name``: to ``a.b``, and to ``a`` (its ``__init__``
  runs first) unless ``a`` is one of the importer's own packages, whose bodies run before
  the importer's;
- ``from a import sub`` for a submodule ``sub``: to ``a.sub``, and to ``a`` unless ``a`` is
  one of the importer's own packages and every imported name a submodule (the interpreter
  imports ``sub`` without reading the half-run ``a``).

Compiled modules run no Python frames: run this in the pure build (``ROBOT_FIL_PURE=1``),
whose modules are the same sources.
"""

from __future__ import annotations

import builtins
import importlib
import json
import sys
import traceback
from pathlib import Path
from types import FrameType, ModuleType
from typing import Any


def modules_of(root: Path, packages: list[str]) -> list[str]:
    """Every module of ``packages`` under ``root``, by its dotted name (packages included)."""
    out = []
    for pkg in packages:
        for p in sorted((root / pkg).rglob("*.py")):
            parts = list(p.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__main__":
                continue  # importing it runs the command
            if parts[-1] == "__init__":
                parts.pop()
            out.append(".".join(parts))
    return out


def cycles(edges: dict[str, list[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    for start in sorted(edges):
        if start in index:
            continue
        work = [(start, iter(sorted(edges.get(start, ()))))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(edges.get(w, ())))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return sorted(out)


def record(packages: list[str], modules: list[str]) -> dict[str, Any]:
    def ours(name: str) -> bool:
        return name.split(".")[0] in packages

    edges: dict[str, set[str]] = {}

    def importer(frame: FrameType | None) -> str | None:
        while frame is not None:
            if frame.f_code.co_name == "<module>":
                name = frame.f_globals.get("__name__", "")
                return name if ours(name) else None
            frame = frame.f_back
        return None

    def note(src: str, full: str, fromlist: list[str], submodules: list[str]) -> None:
        own = {src.rsplit(".", i)[0] for i in range(1, src.count(".") + 1)}
        parts = full.split(".")
        targets = {".".join(parts[:i]) for i in range(1, len(parts))} - own
        if full not in own or not fromlist or len(submodules) < len(fromlist):
            targets.add(full)
        targets.update(f"{full}.{s}" for s in submodules)
        edges.setdefault(src, set()).update(t for t in targets if ours(t) and t != src)

    real_import = builtins.__import__
    real_import_module = importlib.import_module

    def hooked_import(name: str, globals: dict[str, Any] | None = None, locals: Any = None,
                      fromlist: tuple[str, ...] | list[str] | None = (), level: int = 0) -> ModuleType:
        mod = real_import(name, globals, locals, fromlist, level)
        src = importer(sys._getframe(1))
        if src is None:
            return mod
        if level:
            base = (globals or {}).get("__package__") or ""
            for _ in range(level - 1):
                base = base.rpartition(".")[0]
            full = f"{base}.{name}" if name else base
        else:
            full = name
        names = [n for n in (fromlist or ()) if n != "*"]
        subs = [n for n in names if isinstance(sys.modules.get(f"{full}.{n}"), ModuleType)]
        note(src, full, names, subs)
        return mod

    def hooked_import_module(name: str, package: str | None = None) -> ModuleType:
        mod = real_import_module(name, package)
        src = importer(sys._getframe(1))
        if src is not None:
            note(src, mod.__name__, [], [])
        return mod

    builtins.__import__ = hooked_import
    importlib.import_module = hooked_import_module  # type: ignore[assignment]
    failures = {}
    for m in modules:
        try:
            importlib.import_module(m)
        except BaseException:  # noqa: BLE001  (reported, the test names it)
            failures[m] = traceback.format_exc()  # whole: the test prints it
    builtins.__import__ = real_import
    importlib.import_module = real_import_module
    graph = {k: sorted(v) for k, v in sorted(edges.items())}
    return {"modules": modules, "failures": failures, "edges": graph, "cycles": cycles(graph)}


def main(argv: list[str]) -> None:
    root = Path(argv[0]).resolve()
    packages = argv[1:]
    sys.path.insert(0, str(root))
    print(json.dumps(record(packages, modules_of(root, packages))))


if __name__ == "__main__":
    main(sys.argv[1:])
