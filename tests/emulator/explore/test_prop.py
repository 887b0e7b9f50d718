"""The property language: what it may do, what it refuses before any run, what it reads."""

import pytest

from emulator.explore.prop import Property, PropertyError

RESULT = {
    "outcome": "completed", "reason": None,
    "error": {"position_m": 0.05, "heading_deg": 2.0},
    "link": {"motor": {"resends": 0, "nacks": 2}},
    "wheel_speeds_at_end_mm_s": [0.0, 1.5, 0.0, 0.0],
    "events": ["a", "b"],
}


@pytest.mark.parametrize("text, holds", [
    ("error.position_m < 0.1", True),
    ("link.motor.resends == 0", True),
    ("outcome == 'completed' or reason is not None", True),
    ("outcome == \"aborted\"", False),
    ("not (error.position_m > 0.01 and link.motor.nacks >= 2)", False),
    ("abs(error.heading_deg - 4) <= 2", True),
    ("max(wheel_speeds_at_end_mm_s) < 1", False),
    ("wheel_speeds_at_end_mm_s[1] == 1.5", True),
    ("len(events) == 2 and outcome in ('completed', 'aborted')", True),
    ("0 < error.position_m * 1000 // 10 % 7 <= 5", True),
    ("error.position_m if reason is None else 1", True),
    ("-error.heading_deg < -1", True),
])
def test_expressions(text, holds):
    assert Property.parse(text).check(RESULT).holds is holds


def test_the_verdict_names_what_it_read():
    v = Property.parse("link.motor.resends == 0 and error.position_m < 0.01").check(RESULT)
    assert (v.holds, v.value) == (False, False)
    assert v.names == {"link.motor.resends": 0, "error.position_m": 0.05}


@pytest.mark.parametrize("text, message", [
    ("__import__('os')", "the call __import__(...) is not allowed"),
    ("open('/etc/passwd')", "the call open(...) is not allowed"),
    ("error.__class__", "the attribute '__class__' is not allowed"),
    ("_secret", "the name '_secret' is not allowed"),
    ("(lambda: 1)()", "is not allowed"),
    ("[x for x in events]", "ListComp"),
    ("2 ** 1000", "the operator Pow is not allowed"),
    ("events[0:1]", "a subscript other than an integer index is not allowed"),
    ("max(*events)", "*arguments is not allowed"),
    ("round(error.position_m, ndigits=2)", "is not allowed"),
    ("'abc'.upper()", "is not allowed"),
    ("error.position_m <", "is not an expression"),
    ("", "is empty"),
])
def test_refused_before_any_run(text, message):
    with pytest.raises(PropertyError, match=message.replace("(", r"\(").replace(")", r"\)")
                       .replace("*", r"\*").replace("[", r"\[")):
        Property.parse(text)


@pytest.mark.parametrize("text, message", [
    ("link.motr.resends == 0", "no 'link.motr' in the run's result"),
    ("eror.position_m < 1", "no 'eror' in the run's result"),
    ("reason < 1", "cannot be evaluated"),
    ("events * 100000000", "arithmetic needs numbers"),
    ("wheel_speeds_at_end_mm_s[9] == 0", "cannot be evaluated"),
])
def test_a_property_the_result_cannot_answer_is_one_line(text, message):
    with pytest.raises(PropertyError, match=message) as e:
        Property.parse(text).check(RESULT)
    assert "\n" not in str(e.value)


def test_module_function_predicate_from_the_current_directory(tmp_path, monkeypatch):
    (tmp_path / "my_props.py").write_text(
        "def close_enough(r):\n    return r['error']['position_m'] < 0.01\n"
        "def broken(r):\n    raise KeyError('nope')\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    assert Property.parse("my_props:close_enough").check(RESULT).holds is False
    with pytest.raises(PropertyError, match="the predicate raised KeyError"):
        Property.parse("my_props:broken").check(RESULT)
    with pytest.raises(PropertyError, match="has no function 'missing'"):
        Property.parse("my_props:missing")
    with pytest.raises(PropertyError, match="cannot import 'no_such_module_here'"):
        Property.parse("no_such_module_here:f")
