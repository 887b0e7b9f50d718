"""Each command's answer as a named record, derived from its declaration (``protocol.commands``).

``answer_type(cmd)`` is a ``namedtuple`` whose fields are the command's response fields, in
the declared order and with the declared names; an array field is a tuple of its values.
``answer(cmd, values)`` makes one from what ``Layout.values`` unpacked (the fields in the
packed order, arrays spread out), ``fields_of(answer)`` gives the fields back by name in
``Layout.from_values``' form (arrays as lists: what ``parse_response`` returns). Nothing
here names a field: a field added to ``COMMANDS`` is in its answer.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

from protocol.commands import Command

# called through a plain name: a ``namedtuple`` call mypy sees is a class statement to it
# (and to mypyc, which then makes no local of it)
_namedtuple: Any = namedtuple

# CODE -> (the record type, per field its (start, count) in the packed values, or None
# when every field is a scalar and the packed values are the record as they are)
_TYPES: dict[int, tuple[type, tuple[tuple[int, int], ...] | None]] = {}


def _type_name(cmd: Command) -> str:
    return "".join(part.title() for part in cmd.name.split("_")) + "Answer"


def _entry(cmd: Command) -> tuple[type, tuple[tuple[int, int], ...] | None]:
    entry = _TYPES.get(cmd.code)
    if entry is None:
        record: type = _namedtuple(_type_name(cmd), [f.name for f in cmd.response], module=__name__)
        spans: list[tuple[int, int]] = []
        start = 0
        for f in cmd.response:
            spans.append((start, f.count if f.is_array else 0))
            start += f.count
        arrays = any(f.is_array for f in cmd.response)
        entry = _TYPES[cmd.code] = (record, tuple(spans) if arrays else None)
    return entry


def answer_type(cmd: Command) -> type:
    """The record type of ``cmd``'s answer (one per command, made once)."""
    return _entry(cmd)[0]


def answer(cmd: Command, values: tuple[Any, ...]) -> Any:
    """``cmd``'s answer record from its values in the packed order (``Layout.values``)."""
    record, spans = _entry(cmd)
    if spans is None:
        return tuple.__new__(record, values)
    out: list[Any] = []
    for start, count in spans:
        out.append(values[start : start + count] if count else values[start])
    return tuple.__new__(record, out)


def fields_of(record: Any) -> dict[str, Any]:
    """The answer's fields by name, arrays as lists (what ``protocol.parse_response`` gives)."""
    out: dict[str, Any] = {}
    names: tuple[str, ...] = record._fields
    for i in range(len(names)):
        v = record[i]
        out[names[i]] = list(v) if isinstance(v, tuple) else v
    return out
