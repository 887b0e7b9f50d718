"""The compiled (mypyc) and the pure-Python build: chosen as documented, same results.

docs/dev/compiled.md: ``ROBOT_FIL_PURE=1`` runs pure Python; a source edited since the
build runs pure Python with a warning; otherwise an installed compiled build is used.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

import protocol._native as native

ROOT = Path(__file__).resolve().parents[1]
# is a compiled build installed (whatever this process runs: CI also runs the suite pure)?
COMPILED_INSTALLED = native.choose({})[0] == "compiled"
needs_compiled = pytest.mark.skipif(not COMPILED_INSTALLED, reason="no compiled build installed")


def python(code: str, *, pure: bool, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "ROBOT_FIL_PURE"}
    if pure:
        env["ROBOT_FIL_PURE"] = "1"
    return subprocess.run([sys.executable, "-W", "default", "-c", code], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300, check=False)


def write_manifest(path: Path, root: Path, names: list[str]) -> None:
    modules = {n: hashlib.sha256(root.joinpath(*n.split(".")).with_suffix(".py").read_bytes())
               .hexdigest() for n in names}
    path.write_text(json.dumps({"mypy": "test", "modules": modules}))


@pytest.fixture
def tree(tmp_path: Path) -> tuple[Path, Path]:
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "a.py").write_text("X = 1\n")
    (tmp_path / "pkg" / "b.py").write_text("Y = 2\n")
    manifest = tmp_path / "manifest.json"
    write_manifest(manifest, tmp_path, ["pkg.a", "pkg.b"])
    return tmp_path, manifest


def test_matching_sources_choose_the_compiled_build(tree) -> None:
    root, manifest = tree
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert native.choose({}, manifest, root)[0] == "compiled"


@pytest.mark.parametrize(("env", "why"), [
    ({"ROBOT_FIL_PURE": "1"}, "ROBOT_FIL_PURE is set"),
    ({"ROBOT_FIL_PURE": "yes"}, "ROBOT_FIL_PURE is set"),
])
def test_the_environment_variable_chooses_pure(tree, env, why) -> None:
    root, manifest = tree
    assert native.choose(env, manifest, root) == ("pure", why)
    assert native.choose({"ROBOT_FIL_PURE": "0"}, manifest, root)[0] == "compiled"


def test_an_edited_source_runs_pure_with_a_warning(tree) -> None:
    root, manifest = tree
    (root / "pkg" / "b.py").write_text("Y = 3  # edited after the build\n")
    with pytest.warns(RuntimeWarning, match=r"pkg\.b changed since the compiled build"):
        assert native.choose({}, manifest, root) == (
            "pure", "pkg.b changed since the compiled build")


def test_a_deleted_source_or_no_manifest_runs_pure(tree) -> None:
    root, manifest = tree
    (root / "pkg" / "a.py").unlink()
    with pytest.warns(RuntimeWarning, match=r"pkg\.a"):
        assert native.choose({}, manifest, root)[0] == "pure"
    no_log = root / "absent.txt"
    assert native.choose({}, root / "absent.json", root, no_log) == (
        "pure", "no compiled build installed")
    manifest.write_text("{not json")
    assert native.choose({}, manifest, root, no_log) == ("pure", "no compiled build installed")


def test_with_no_compiled_build_the_reason_repeats_what_the_install_said(tree) -> None:
    root, _ = tree
    log = root / "build.txt"
    log.write_text("pure Python: the compiled build failed (gcc exited 1)\n")
    with pytest.warns(RuntimeWarning, match=r"running pure Python: the install's compiled "
                                            r"build did not succeed \(pure Python: the compiled "
                                            r"build failed \(gcc exited 1\)\)"):
        assert native.choose({}, root / "absent.json", root, log) == (
            "pure", "no compiled build installed (the install: pure Python: the compiled build "
                    "failed (gcc exited 1))")
    log.write_text("pure Python: ROBOT_FIL_PURE is set\n")  # asked for: no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert native.choose({}, root / "absent.json", root, log)[0] == "pure"


TINY = ["protocol.tiny", "emulator.tiny", "host.tiny"]


def copy_build_tree(dest: Path, compiled: list[str] = TINY) -> None:
    """setup.py and pyproject.toml beside three one-module packages: builds in seconds.
    pyproject.toml's list of compiled modules is ``compiled``."""
    for name in ("setup.py", "README.md"):
        shutil.copy(ROOT / name, dest / name)
    text = (ROOT / "pyproject.toml").read_text()
    listed = re.compile(r"^compiled = \[.*?^\]$", re.M | re.S)
    assert listed.search(text), "pyproject.toml has no [tool.robot-fil] compiled list"
    (dest / "pyproject.toml").write_text(listed.sub(f"compiled = {json.dumps(compiled)}", text))
    for pkg in ("protocol", "emulator", "host"):
        (dest / pkg).mkdir()
        (dest / pkg / "__init__.py").write_text("")
        (dest / pkg / "tiny.py").write_text("def twice(x: int) -> int:\n    return 2 * x\n")


def test_the_compiled_list_names_modules_that_exist() -> None:
    import tomllib

    names = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["robot-fil"]["compiled"]
    assert names and len(set(names)) == len(names)
    missing = [n for n in names if not ROOT.joinpath(*n.split(".")).with_suffix(".py").is_file()]
    assert missing == []


@pytest.mark.timeout(120)
@pytest.mark.parametrize(("listed", "said"), [
    ("emulator.gone", "pyproject.toml lists emulator.gone, which has no source (emulator/gone.py)"),
    ("host.__init__", "pyproject.toml lists host.__init__, which cannot be compiled"),
    ("protocol._native", "pyproject.toml lists protocol._native, which cannot be compiled"),
    ("tests.helpers", "pyproject.toml lists tests.helpers, which cannot be compiled"),
])
def test_a_bad_entry_in_the_compiled_list_installs_pure_python_and_says_which(
        tmp_path: Path, listed: str, said: str) -> None:
    copy_build_tree(tmp_path, [*TINY, listed])
    res = setup_py(tmp_path, "build_ext", "--inplace")
    assert res.returncode == 0, res.stdout + res.stderr  # the pure package still installs
    log = (tmp_path / "protocol" / "_native_build.txt").read_text()
    assert log.startswith(f"pure Python: {said}"), log
    assert len(log.splitlines()) == 1
    assert not (tmp_path / "protocol" / "_native_manifest.json").exists()


def setup_py(cwd: Path, *args: str, **env: str) -> subprocess.CompletedProcess[str]:
    full = {k: v for k, v in os.environ.items() if k != "ROBOT_FIL_PURE"} | env
    return subprocess.run([sys.executable, "setup.py", *args], cwd=cwd, env=full,
                          capture_output=True, text=True, timeout=600, check=False)


@pytest.mark.timeout(120)
@pytest.mark.parametrize("args", [["--name"], ["--version"], ["egg_info"]])
def test_metadata_commands_leave_an_installed_build_alone(tmp_path: Path, args) -> None:
    copy_build_tree(tmp_path)
    manifest = tmp_path / "protocol" / "_native_manifest.json"
    manifest.write_text('{"modules": {}}')
    res = setup_py(tmp_path, *args)
    assert res.returncode == 0, res.stdout + res.stderr
    assert manifest.read_text() == '{"modules": {}}', res.stdout + res.stderr
    assert not (tmp_path / "protocol" / "_native_build.txt").exists()


@pytest.mark.timeout(600)
def test_a_source_mypyc_refuses_is_named_in_the_reason(tmp_path: Path) -> None:
    copy_build_tree(tmp_path)
    (tmp_path / "host" / "tiny.py").write_text("class Oops(RuntimeError):\n    pass\n")
    res = setup_py(tmp_path, "build_ext", "--inplace")
    assert res.returncode == 0, res.stdout + res.stderr
    said = (tmp_path / "protocol" / "_native_build.txt").read_text()
    assert said.startswith("pure Python: mypyc could not compile the sources: host/tiny.py:1: "
                           "error: Inheriting from most builtin types is unimplemented"), said
    assert not (tmp_path / "protocol" / "_native_manifest.json").exists()


@pytest.mark.timeout(600)
def test_a_failed_c_build_says_why_and_leaves_no_manifest(tmp_path: Path) -> None:
    copy_build_tree(tmp_path)
    manifest = tmp_path / "protocol" / "_native_manifest.json"
    manifest.write_text('{"modules": {}}')  # an older build's
    res = setup_py(tmp_path, "build_ext", "--inplace", CC="false")
    assert res.returncode == 0, res.stdout + res.stderr  # the pure package still installs
    assert "robot-fil: pure Python: the compiled build failed" in res.stderr, res.stderr
    assert not manifest.exists()
    said = (tmp_path / "protocol" / "_native_build.txt").read_text()
    # in one line, whichever setuptools runs the compiler (the error's type differs)
    assert re.match(r"pure Python: the compiled build failed \((command '\S*false' failed "
                    r"with exit code 1|false exited with status 1 on build/\S+\.c)\)", said), said
    assert len(said.splitlines()) == 1
    shutil.copy(ROOT / "protocol" / "_native.py", tmp_path / "protocol" / "_native.py")
    reason = python("import protocol._native as n; print(n.REASON)", pure=False, cwd=tmp_path)
    assert reason.stdout.strip() == f"no compiled build installed (the install: {said.strip()})", (
        reason.stdout + reason.stderr)
    # and every program says so on stderr until the build is fixed
    assert "robot-fil: running pure Python: the install's compiled build did not succeed (pure " \
           "Python: the compiled build failed (" in reason.stderr, reason.stderr


WHICH = "import emulator.clock as c, protocol._native as n; print(n.BUILD, c.__file__)"


@needs_compiled
def test_the_installed_build_loads_compiled_modules_and_the_variable_switches_them_off() -> None:
    compiled = python(WHICH, pure=False)
    build, path = compiled.stdout.split()
    assert build == "compiled" and not path.endswith(".py"), compiled.stdout + compiled.stderr
    pure = python(WHICH, pure=True)
    build, path = pure.stdout.split()
    assert build == "pure" and path.endswith("emulator/clock.py"), pure.stdout + pure.stderr


@needs_compiled
def test_an_edited_checkout_never_runs_stale_compiled_code(tmp_path: Path) -> None:
    """A copy of the installed tree (sources, extensions, manifest) with one source edited."""
    copy = tmp_path / "checkout"
    for pkg in ("protocol", "emulator", "host"):
        shutil.copytree(ROOT / pkg, copy / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    for so in ROOT.glob("*.so"):  # the group library the compiled modules share
        (copy / so.name).write_bytes(so.read_bytes())
    code = f"import sys; sys.path.insert(0, {str(copy)!r}); " + WHICH
    fresh = python(code, pure=False, cwd=copy)
    assert fresh.stdout.split()[0] == "compiled", fresh.stdout + fresh.stderr
    clock = copy / "emulator" / "clock.py"
    clock.write_text(clock.read_text() + "\n# edited after the build\n")
    stale = python(code, pure=False, cwd=copy)
    build, path = stale.stdout.split()
    assert build == "pure" and path == str(clock), stale.stdout + stale.stderr
    assert "emulator.clock changed since the compiled build" in stale.stderr


RUN = ["run", "--json", "--seed", "7", "--fault", "nack:address=0x11,start_s=20,duration_s=0.05"]


def robot_emu(args: list[str], *, pure: bool) -> dict:
    code = f"from emulator.cli import main; main({args!r})"
    res = python(code, pure=pure)
    assert res.returncode == 0, res.stdout + res.stderr
    return json.loads(res.stdout)


@needs_compiled
@pytest.mark.timeout(300)
def test_the_same_seed_gives_the_same_run_compiled_and_pure() -> None:
    compiled = robot_emu(RUN, pure=False)
    pure = robot_emu(RUN, pure=True)
    assert (compiled["build"], pure["build"]) == ("compiled", "pure")
    assert compiled["faults"] and any(compiled["link"]["sensor"].values())  # the fault was hit
    for d in (compiled, pure):  # what only the wall clock or the build decides
        for key in ("wall_time_s", "realtime_factor", "build"):
            d.pop(key)
    assert compiled == pure  # truth, estimate, link counters, outcome, faults, events
