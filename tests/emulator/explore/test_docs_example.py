"""docs/explore.md's property test with emulator.strategies passes, run by pytest from a
fresh directory (as the README's plugin example is)."""

import pathlib

import pytest

DOC = (pathlib.Path(__file__).resolve().parents[3] / "docs" / "explore.md").read_text()


@pytest.mark.timeout(600)  # a pytest process; this guards a hang
def test_the_documented_property_test_passes(pytester):
    example = DOC.split("```python", 1)[1].split("```", 1)[0]
    assert "emulator.strategies" in example and "emulated_robot_factory" in example
    pytester.makeini("[pytest]\nasyncio_default_fixture_loop_scope = function\n")
    pytester.makepyfile(test_faulty_identify=example)
    pytester.runpytest_subprocess("-p", "no:cacheprovider").assert_outcomes(passed=1)
