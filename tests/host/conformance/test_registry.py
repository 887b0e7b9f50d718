"""The checks as data: names, sections and docs that hold, and docs/conformance.md generated
from them."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from host.conformance import all_checks, check
from host.conformance.registry import CHECKS

SPEC = Path("/work/shared/spec")
REPO = Path(__file__).resolve().parents[3]


def test_names_are_unique_and_every_check_has_a_rule_and_a_section():
    checks = all_checks()
    assert len({c.name for c in checks}) == len(checks)
    for c in checks:
        assert re.fullmatch(r"(protocol-v[12] [0-9.\-]+|hardware 2 \(AS1540\))", c.section), c
        assert c.doc and c.modules


@pytest.mark.skipif(not SPEC.exists(), reason="the spec is not on this machine")
def test_every_section_exists_in_its_spec():
    for c in all_checks():
        if not c.section.startswith("protocol"):
            continue
        doc, number = c.section.split(" ")
        top = number.split(".")[0].split("-")[0]
        text = (SPEC / f"{doc}.md").read_text()
        assert re.search(rf"^## {top}\. ", text, re.M), c


def test_the_motion_checks_are_marked():
    moving = {c.name for c in all_checks() if c.needs_motion}
    assert moving == {"motion.bad_value", "motion.set_speed", "motion.set_duty", "motion.watchdog",
                      "motion.watchdog_boot_default"}


def test_a_check_without_a_rule_or_twice_is_refused():
    with pytest.raises(ValueError, match="docstring"):
        check("x.no_doc", "protocol-v1 3")(lambda t: "")
    with pytest.raises(ValueError, match="twice"):
        check(CHECKS[0].name, "protocol-v1 3")(all_checks)
    with pytest.raises(ValueError, match="unknown module"):
        check("x.bad_module", "protocol-v1 3", ("wheel",))(all_checks)


@pytest.mark.timeout(120)
def test_docs_conformance_md_is_current():
    res = subprocess.run([sys.executable, "docs/gen_conformance_md.py", "--check"],
                         capture_output=True, text=True, cwd=REPO)
    assert res.returncode == 0, res.stdout + res.stderr
    text = (REPO / "docs/conformance.md").read_text()
    for c in all_checks():
        assert f"| `{c.name}` | {c.section} |" in text


@pytest.mark.timeout(120)
def test_the_suite_imports_nothing_of_the_emulator():
    code = ("import sys, host.conformance.cli as c; from host.conformance import all_checks; "
            "all_checks(); bad = sorted(m for m in sys.modules if m.split('.')[0] == 'emulator'); "
            "assert not bad, bad")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert res.returncode == 0, res.stdout + res.stderr
