"""protocol.answers: every command's answer is a record named by its declaration."""

from __future__ import annotations

import pytest

import protocol
from protocol.answers import answer, answer_type, fields_of

COMMANDS = sorted(protocol.COMMANDS, key=lambda c: c.code)


def _sample(cmd: protocol.Command) -> dict[str, object]:
    """A response of ``cmd`` with a different in-range value in every field."""
    out: dict[str, object] = {}
    for k, f in enumerate(cmd.response):
        lo = f.lo if f.lo is not None else 0
        hi = f.hi if f.hi is not None else lo + 100
        values = [f.choices[0] if f.choices else min(hi, lo + k + i) for i in range(f.count)]
        out[f.name] = values if f.is_array else values[0]
    return out


@pytest.mark.parametrize("cmd", COMMANDS, ids=lambda c: c.name)
def test_the_answer_has_the_declared_fields_in_order(cmd: protocol.Command) -> None:
    assert answer_type(cmd)._fields == tuple(f.name for f in cmd.response)
    assert answer_type(cmd) is answer_type(cmd)  # made once


@pytest.mark.parametrize("cmd", COMMANDS, ids=lambda c: c.name)
def test_the_answer_of_a_response_is_what_parse_response_decodes(cmd: protocol.Command) -> None:
    frame = protocol.encode_response(cmd, _sample(cmd))
    record = answer(cmd, protocol.parse_response_values(cmd, frame))
    assert fields_of(record) == protocol.parse_response(cmd, frame)
    for f in cmd.response:  # arrays are tuples of their values, by the declared name
        value = getattr(record, f.name)
        assert isinstance(value, tuple) == f.is_array
        assert (list(value) if f.is_array else value) == protocol.parse_response(cmd, frame)[f.name]
