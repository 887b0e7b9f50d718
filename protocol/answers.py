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
from collections.abc import Callable
from typing import Any, Final

from protocol.commands import Command

# called through plain names: a ``namedtuple`` call mypy sees is a class statement to it
# (and to mypyc, which then makes no local of it); ``tuple.__new__`` looked up once (a
# compiled ``tuple.__new__(...)`` looks the method up on every call)
_namedtuple: Any = namedtuple
_TUPLE_NEW: Final[Callable[..., Any]] = tuple.__new__


class AnswerMaker:
    """How one command's answer record is made from its values in the packed order."""

    def __init__(self, cmd: Command) -> None:
        name = "".join(part.title() for part in cmd.name.split("_")) + "Answer"
        self.record: type = _namedtuple(name, [f.name for f in cmd.response], module=__name__)
        # per field its first value and, for an array, its count (0: a scalar)
        spans: list[tuple[int, int]] = []
        start = 0
        for f in cmd.response:
            spans.append((start, f.count if f.is_array else 0))
            start += f.count
        self.spans = tuple(spans)
        self.arrays = any(f.is_array for f in cmd.response)

    def make(self, values: tuple[Any, ...]) -> Any:
        """The record of ``values`` (``Layout.values``' form: arrays spread out)."""
        if not self.arrays:  # the values are the record's fields as they are
            return _TUPLE_NEW(self.record, values)
        out: list[Any] = []
        for start, count in self.spans:
            out.append(values[start : start + count] if count else values[start])
        return _TUPLE_NEW(self.record, out)


_MAKERS: dict[int, AnswerMaker] = {}  # by CODE, made once


def maker(cmd: Command) -> AnswerMaker:
    """The ``AnswerMaker`` of ``cmd`` (one per command)."""
    made = _MAKERS.get(cmd.code)
    if made is None:
        made = _MAKERS[cmd.code] = AnswerMaker(cmd)
    return made


def answer_type(cmd: Command) -> type:
    """The record type of ``cmd``'s answer (one per command, made once)."""
    return maker(cmd).record


def answer(cmd: Command, values: tuple[Any, ...]) -> Any:
    """``cmd``'s answer record from its values in the packed order (``Layout.values``)."""
    return maker(cmd).make(values)


def fields_of(record: Any) -> dict[str, Any]:
    """The answer's fields by name, arrays as lists (what ``protocol.parse_response`` gives)."""
    out: dict[str, Any] = {}
    names: tuple[str, ...] = record._fields
    for i in range(len(names)):
        v = record[i]
        out[names[i]] = list(v) if isinstance(v, tuple) else v
    return out
