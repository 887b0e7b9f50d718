"""robot-conformance: exit codes, faults named in the output, JSON, and JUnit read back by a real
XML parser."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest
from click.testing import CliRunner

from host.conformance import all_checks
from host.conformance.cli import main


def invoke(*args: str):
    return CliRunner().invoke(main, ["--no-progress", *args])


def as_results(out: str) -> dict[str, dict]:
    data = json.loads(out)
    return {f"{r['module']}.{r['check']}": r for r in data["results"]}


@pytest.mark.timeout(60)
def test_the_emulated_robot_passes_and_exits_0():
    res = invoke("--emulated", "--seed", "2", "--module", "all")
    assert res.exit_code == 0, res.output
    assert "0 failed" in res.output
    assert "exchange.no_request" in res.output and "protocol-v1 3.6" in res.output


@pytest.mark.timeout(60)
@pytest.mark.parametrize("fault, module, check, seen", [
    ("slow_module:module=motor,factor=10", "motor", "ready.answer_after", "BUSY"),
    ("slow_module:module=sensor,factor=10", "sensor", "ready.busy_before", "BUSY"),
    ("nack:address=0x11,start_s=0.5,duration_s=0.2", "sensor", None, "not acknowledged"),
])
def test_a_fault_is_a_named_failure(fault, module, check, seen):
    res = invoke("--emulated", "--module", module, "--fault", fault, "--json")
    assert res.exit_code == 1, res.output
    results = as_results(res.output)
    failed = {k: r for k, r in results.items() if r["status"] == "fail"}
    if check is not None:
        assert f"{module}.{check}" in failed
        assert seen in failed[f"{module}.{check}"]["seen"]
    else:  # a NACK window: the checks that ran inside it fail, the ones before pass
        assert failed and all(seen in r["seen"] for r in failed.values())
        assert results[f"{module}.discovery"]["status"] == "pass"


@pytest.mark.timeout(60)
def test_junit_is_valid_xml_with_one_testcase_per_check(tmp_path):
    path = tmp_path / "conformance.xml"
    res = invoke("--emulated", "--fault", "slow_module:module=motor,factor=10",
                 "--junit", str(path))
    assert res.exit_code == 1
    root = ET.parse(path).getroot()
    assert root.tag == "testsuites"
    suites = {s.get("name"): s for s in root.findall("testsuite")}
    assert set(suites) == {"robot-conformance.motor", "robot-conformance.sensor",
                           "robot-conformance.adc"}
    cases = root.findall("testsuite/testcase")
    per_module = {m: [c for c in all_checks() if m in c.modules] for m in ("motor", "sensor", "adc")}
    assert len(cases) == sum(len(v) for v in per_module.values())
    for suite in suites.values():
        rows = suite.findall("testcase")
        assert int(suite.get("tests")) == len(rows)
        assert int(suite.get("failures")) == sum(r.find("failure") is not None for r in rows)
        assert int(suite.get("skipped")) == sum(r.find("skipped") is not None for r in rows)
    failures = {c.get("name"): c.find("failure") for c in suites["robot-conformance.motor"]
                if c.find("failure") is not None}
    assert "ready.answer_after" in failures
    assert "protocol-v1 7" in failures["ready.answer_after"].text
    assert "BUSY" in failures["ready.answer_after"].get("message")
    skipped = [c for c in cases if c.find("skipped") is not None]
    assert any(c.find("skipped").get("message") == "module speaks v1" for c in skipped)


@pytest.mark.timeout(60)
def test_json_has_every_check_with_its_section():
    res = invoke("--emulated", "--module", "adc", "--json")
    assert res.exit_code == 0
    data = json.loads(res.output)
    assert data["summary"] == {"total": 3, "pass": 3, "fail": 0, "skipped": 0}
    assert {r["section"] for r in data["results"]} == {"hardware 2 (AS1540)"}


@pytest.mark.timeout(60)
@pytest.mark.parametrize(("args", "target"), [
    (["--emulated"], "emulated robot (scenario default)"),
    (["--emulated", "--seed", "4"], "emulated robot (scenario default, seed 4)"),
])
def test_json_reads_as_written(args, target):
    res = invoke(*args, "--module", "motor", "--json")
    data = json.loads(res.output)
    assert data["target"] == target
    for r in data["results"]:
        assert r["duration_s"] == round(r["duration_s"], 6)  # no float noise in the last digits
        assert " a IDENTIFY" not in r["seen"] + r["expected"]


def test_a_failed_identify_expects_an_identify_response():
    from host.conformance.frames import a_response

    assert [a_response(n) for n in ("IDENTIFY", "GET_STATUS")] == [
        "an IDENTIFY response", "a GET_STATUS response"]


@pytest.mark.timeout(60)
def test_progress_in_a_log_is_not_a_second_list_of_the_checks():
    res = CliRunner().invoke(main, ["--emulated", "--module", "adc"])  # stderr is no terminal
    assert res.exit_code == 0
    progress = [ln for ln in res.stderr.splitlines() if ln.startswith("robot-conformance: ")]
    assert progress == [progress[-1]] and progress[-1].startswith("robot-conformance: 3/3 checks, 0 failed, ")
    assert "adc.present" not in res.stderr  # the table, on stdout, names every check once
    assert res.stdout.count("adc.present") == 1


@pytest.mark.parametrize("args, message", [
    (["--emulated", "--bus", "1"], "exclude each other"),
    (["--fault", "nack:address=0x10"], "need --emulated"),
    (["--seed", "3"], "need --emulated"),
    (["--emulated", "--fault", "nack:adress=0x10"], "unknown parameter"),
    (["--emulated", "--fault", "no_such_fault"], "unknown fault"),
    (["--emulated", "--tolerance-ms", "-1"], "tolerance-ms"),
    (["--emulated", "--protocol", "3"], "--protocol"),
    (["--bus", "97"], "/dev/i2c-97"),
])
def test_usage_mistakes_exit_2_naming_the_flag(args, message):
    res = invoke(*args)
    assert res.exit_code == 2
    assert message in res.output
