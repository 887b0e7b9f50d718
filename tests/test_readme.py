"""The README's promises: its example test passes, its commands exist."""

import pathlib
import re

import pytest
from click.testing import CliRunner

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_readme_starts_with_install_run_and_test_commands():
    first_block = README.split("```sh", 1)[1].split("```", 1)[0]
    commands = [ln.split("#")[0].strip() for ln in first_block.strip().splitlines()]
    assert commands == ['pip install -e ".[test]"', "robot-emu run", "python -m pytest"]
    ci = (ROOT / ".ci" / "run").read_text()
    assert "\npython -m pytest\n" in ci  # exactly the README's command


@pytest.mark.timeout(300)  # a pytest process; this guards a hang
def test_readme_plugin_example_passes(pytester):
    example = README.split("```python", 1)[1].split("```", 1)[0]
    pytester.makeini("[pytest]\nasyncio_default_fixture_loop_scope = function\n")
    pytester.makepyfile(test_example=example)
    pytester.runpytest_subprocess("-p", "no:cacheprovider").assert_outcomes(passed=1)


@pytest.mark.timeout(300)
def test_readme_async_example_passes(pytester):
    section = README.split("## Async host code", 1)[1]
    example = section.split("```python", 1)[1].split("```", 1)[0]
    assert len(example.strip().splitlines()) <= 14  # short enough to read at a glance
    pytester.makeini("[pytest]\nasyncio_default_fixture_loop_scope = function\n")
    pytester.makepyfile(test_async_example=example)
    pytester.runpytest_subprocess("-p", "no:cacheprovider").assert_outcomes(passed=1)


def test_commands_listed_in_the_readme_exist():
    from emulator.cli import main as emu
    from host.cli import main as host

    for sub in sorted(set(re.findall(r"^robot-emu (\w+)", README, re.M))):
        assert CliRunner().invoke(emu, [sub, "--help"]).exit_code == 0, sub
    for sub in ("identify", "run"):
        assert CliRunner().invoke(host, [sub, "--help"]).exit_code == 0, sub
