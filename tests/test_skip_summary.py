"""The suite's own summary of skipped tests (tests/skip_summary.py)."""

import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]

SKIPPING = '''
import pytest

needs_thing = pytest.mark.skipif(True, reason="thing unavailable: pip install thing")


@needs_thing
def test_a():
    pass


@needs_thing
def test_b():
    pass


def test_c():
    pytest.skip("no robot here")


def test_d():
    pass
'''


@pytest.mark.timeout(120)  # a pytest process
def test_quiet_run_says_what_was_skipped_and_why(pytester, monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(ROOT))
    pytester.makepyfile(test_skipping=SKIPPING)
    result = pytester.runpytest_subprocess("-q", "-p", "tests.skip_summary", "-p", "no:cacheprovider")
    result.assert_outcomes(passed=1, skipped=3)
    lines = [ln for ln in result.stdout.lines if " skipped: " in ln]
    assert lines == ["2 skipped: thing unavailable: pip install thing", "1 skipped: no robot here"]
