"""The property an exploration checks on each run's result: an expression, or a predicate.

``--property`` is either ``module:function`` (a Python predicate called with the run's
``--json`` result as a dict) or an expression over that result, parsed with ``ast`` and
interpreted here, never given to ``eval``. The expression may use: constants (numbers,
strings, True/False/None), dotted names into the result (``error.position_m``,
``link.motor.resends``), an integer index into a list (``wheel_speeds_at_end_mm_s[0]``),
comparisons (``< <= > >= == != is is not in not in``), ``and or not``, ``+ - * / // %``,
``x if c else y``, list and tuple literals, and the calls ``abs min max len round``. Anything
else (other calls, a name or attribute beginning with ``_``, ``**``, lambdas, comprehensions,
slices) is refused with one line before any run. An unknown name is found at the first
result, also as one line.
"""

from __future__ import annotations

import ast
import importlib
import operator
import re
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


class PropertyError(ValueError):
    """A property that cannot be checked; the message names the part that is wrong."""


FUNCTIONS: dict[str, Callable[..., Any]] = {"abs": abs, "min": min, "max": max, "len": len,
                                            "round": round}
_BINARY: dict[type, Callable[[Any, Any], Any]] = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod}
_COMPARE: dict[type, Callable[[Any, Any], Any]] = {ast.Eq: operator.eq, ast.NotEq: operator.ne, ast.Lt: operator.lt,
            ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge,
            ast.Is: operator.is_, ast.IsNot: operator.is_not,
            ast.In: lambda a, b: a in b, ast.NotIn: lambda a, b: a not in b}
_UNARY: dict[type, Callable[[Any], Any]] = {ast.Not: operator.not_, ast.USub: operator.neg, ast.UAdd: operator.pos}
_PREDICATE = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")


@dataclass
class Verdict:
    """What the property said of one result: whether it holds, its value, and the value
    of every name it read (for the report)."""

    holds: bool
    value: Any
    names: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"holds": self.holds, "value": self.value, "names": self.names}


class Property:
    """A checked ``--property``: ``Property.parse(text)``, then ``check(result)``."""

    def __init__(self, text: str, tree: ast.expr | None,
                 predicate: Callable[[dict[str, Any]], Any] | None) -> None:
        self.text = text
        self._tree = tree
        self._predicate = predicate

    @classmethod
    def parse(cls, text: str) -> Property:
        """The property, or PropertyError naming what is not allowed (nothing has run)."""
        text = text.strip()
        if not text:
            raise PropertyError("--property is empty")
        if _PREDICATE.match(text):
            return cls(text, None, _load_predicate(text))
        try:
            tree = ast.parse(text, mode="eval").body
        except SyntaxError as e:
            raise PropertyError(f"--property {text!r} is not an expression: {e.msg}") from None
        _check(tree, text)
        return cls(text, tree, None)

    def check(self, result: Mapping[str, Any]) -> Verdict:
        """Whether the property holds for ``result``; PropertyError when it cannot be
        evaluated on it (an unknown name, a comparison of a number with None...)."""
        if self._predicate is not None:
            try:
                value = self._predicate(dict(result))
            except Exception as e:  # the user's code: its failure is named, not a traceback
                raise PropertyError(f"--property {self.text}: the predicate raised "
                                    f"{type(e).__name__}: {e}") from None
            return Verdict(bool(value), _plain(value))
        assert self._tree is not None
        names: dict[str, Any] = {}
        try:
            value = _Eval(result, names).eval(self._tree)
        except PropertyError as e:
            raise PropertyError(f"--property {self.text!r}: {e}") from None
        except (TypeError, ValueError, ZeroDivisionError, IndexError) as e:
            raise PropertyError(f"--property {self.text!r} cannot be evaluated on this run's "
                                f"result: {e}") from None
        return Verdict(bool(value), _plain(value), names)

    def names(self) -> list[str]:
        """The dotted names the expression reads (none for a predicate)."""
        if self._tree is None:
            return []
        return sorted({_dotted(n) for n in ast.walk(self._tree)
                       if isinstance(n, ast.Attribute | ast.Name) and _dotted(n)
                       and not _is_function(n)})


# -- checking the tree before anything runs ------------------------------------------
def _check(node: ast.AST, text: str) -> None:
    def refuse(what: str) -> PropertyError:
        return PropertyError(f"--property {text!r}: {what} is not allowed (comparisons, "
                             "and/or/not, arithmetic, constants, dotted names, "
                             f"{'/'.join(FUNCTIONS)}; docs/explore.md)")

    if isinstance(node, ast.Constant):
        if not isinstance(node.value, int | float | str | bool | type(None)):
            raise refuse(f"the constant {node.value!r}")
        return
    if isinstance(node, ast.Name):
        if node.id.startswith("_"):
            raise refuse(f"the name {node.id!r}")
        return
    if isinstance(node, ast.Attribute):
        if node.attr.startswith("_"):
            raise refuse(f"the attribute {node.attr!r}")
        if not isinstance(node.value, ast.Name | ast.Attribute | ast.Subscript):
            raise refuse("an attribute of anything but a name")
        _check(node.value, text)
        return
    if isinstance(node, ast.Subscript):
        index = node.slice
        if not (isinstance(index, ast.Constant) and isinstance(index.value, int)
                and not isinstance(index.value, bool)):
            raise refuse("a subscript other than an integer index")
        _check(node.value, text)
        return
    if isinstance(node, ast.Call):
        if not (isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS) or node.keywords:
            raise refuse(f"the call {ast.unparse(node.func)}(...)")
        for a in node.args:
            if isinstance(a, ast.Starred):
                raise refuse("*arguments")
            _check(a, text)
        return
    allowed: tuple[tuple[type, tuple[type, ...]], ...] = (
        (ast.BoolOp, ()), (ast.Compare, ()), (ast.IfExp, ()), (ast.List, ()), (ast.Tuple, ()),
        (ast.BinOp, tuple(_BINARY)), (ast.UnaryOp, tuple(_UNARY)))
    for cls, ops in allowed:
        if isinstance(node, cls):
            op = getattr(node, "op", None)
            if ops and not isinstance(op, ops):
                raise refuse(f"the operator {type(op).__name__}")
            for child in ast.iter_child_nodes(node):
                if not isinstance(child, ast.operator | ast.unaryop | ast.boolop | ast.cmpop
                                  | ast.expr_context):
                    _check(child, text)
            return
    raise refuse(f"{type(node).__name__} ({ast.unparse(node)})" if isinstance(node, ast.expr)
                 else type(node).__name__)


# -- evaluating on one result ----------------------------------------------------------
class _Eval:
    def __init__(self, result: Mapping[str, Any], names: dict[str, Any]) -> None:
        self.result = result
        self.names = names

    def eval(self, node: ast.expr) -> Any:
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, ast.Name | ast.Attribute | ast.Subscript):
            found = self._lookup(node)
            self.names[ast.unparse(node)] = _plain(found)  # the whole name, not its parts
            return found
        if isinstance(node, ast.BoolOp):
            is_and = isinstance(node.op, ast.And)
            value: Any = None
            for v in node.values:  # short-circuit, as Python: the first deciding value
                value = self.eval(v)
                if bool(value) != is_and:
                    return value
            return value
        if isinstance(node, ast.UnaryOp):
            return _UNARY[type(node.op)](self.eval(node.operand))
        if isinstance(node, ast.BinOp):
            left, right = self.eval(node.left), self.eval(node.right)
            if not all(isinstance(v, int | float) for v in (left, right)):  # no 'x' * 10**9
                raise TypeError(f"{ast.unparse(node)}: arithmetic needs numbers, got "
                                f"{type(left).__name__} and {type(right).__name__}")
            return _BINARY[type(node.op)](left, right)
        if isinstance(node, ast.Compare):
            left = self.eval(node.left)
            for op, comp in zip(node.ops, node.comparators, strict=True):
                right = self.eval(comp)
                if not _COMPARE[type(op)](left, right):
                    return False
                left = right
            return True
        if isinstance(node, ast.IfExp):
            return self.eval(node.body) if self.eval(node.test) else self.eval(node.orelse)
        if isinstance(node, ast.List | ast.Tuple):
            return [self.eval(e) for e in node.elts]
        if isinstance(node, ast.Call):
            assert isinstance(node.func, ast.Name)
            return FUNCTIONS[node.func.id](*(self.eval(a) for a in node.args))
        raise PropertyError(f"cannot evaluate {ast.unparse(node)}")  # _check refused it

    def _lookup(self, node: ast.Name | ast.Attribute | ast.Subscript) -> Any:
        if isinstance(node, ast.Name):
            if node.id not in self.result:
                raise PropertyError(f"no {node.id!r} in the run's result (it has "
                                    f"{', '.join(sorted(self.result))})")
            value = self.result[node.id]
        elif isinstance(node, ast.Attribute):
            inner = self._lookup(node.value)  # type: ignore[arg-type]
            if not isinstance(inner, Mapping) or node.attr not in inner:
                has = ", ".join(sorted(inner)) if isinstance(inner, Mapping) else type(inner).__name__
                raise PropertyError(f"no {_dotted(node)!r} in the run's result "
                                    f"({_dotted(node.value)} has {has})")
            value = inner[node.attr]
        else:
            inner = self._lookup(node.value)  # type: ignore[arg-type]
            index = node.slice.value  # type: ignore[attr-defined]
            if not isinstance(inner, list):
                raise PropertyError(f"{_dotted(node.value)} is not a list")
            value = inner[index]
        return value


def _dotted(node: ast.AST) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        inner = _dotted(node.value)
        return f"{inner}.{node.attr}" if inner else ""
    if isinstance(node, ast.Subscript):
        return ast.unparse(node)
    return ""


def _is_function(node: ast.AST) -> bool:
    return isinstance(node, ast.Name) and node.id in FUNCTIONS


def _plain(value: Any) -> Any:
    """A JSON-able copy of a value the property read or returned."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return repr(value)


def _load_predicate(text: str) -> Callable[[dict[str, Any]], Any]:
    """``module:function``; the module is looked for on the path and in the current
    directory (as ``python -m`` would)."""
    module_name, _, fn_name = text.partition(":")
    cwd = str(Path.cwd())
    added = cwd not in sys.path
    if added:
        sys.path.insert(0, cwd)
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise PropertyError(f"--property {text}: cannot import {module_name!r} ({e})") from None
    except Exception as e:  # the user's module failed as it was imported
        raise PropertyError(f"--property {text}: importing {module_name!r} raised "
                            f"{type(e).__name__}: {e}") from None
    finally:
        if added:
            sys.path.remove(cwd)
    fn = getattr(module, fn_name, None)
    if not callable(fn):
        raise PropertyError(f"--property {text}: {module_name} has no function {fn_name!r}")
    return fn
