"""The docs' shell blocks as executable documentation.

Every fenced ``sh`` block of README.md and docs/ has, on the line above it, an HTML
comment (invisible where the Markdown is rendered) that says how it is checked::

    <!-- shell-check: expect="outcome: completed" exit=4 -->
    <!-- shell-check: skip="why it is not run here" -->

Keys (shell words; ``expect``, ``file`` and ``needs`` repeat):

- ``expect="TEXT"``: TEXT is in the block's output (stdout and stderr);
- ``exit=N``: the block's exit status (its last command's), default 0;
- ``file=PATH``: the block wrote PATH;
- ``lines=2`` or ``lines=1-3``: run only these of the block's commands (a
  continued line is one command), e.g. leaving out one that needs the real robot;
- ``sub="OLD=>NEW"``: the cheaper form of a long block: OLD replaced by NEW before it
  runs (a smaller campaign spec, say);
- ``needs=devnode`` (runs only where the devnode tests run) or ``needs=PROGRAM``;
- ``skip="REASON"``: not run (a synopsis, an install, a background server).

A block runs with bash in a fresh folder that has the repository's ``docs``, ``emulator``,
``host`` and ``tests`` (so paths in the docs resolve), with this Python's programs first on PATH.
No output of any block may hold a traceback.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from tests.devnode_check import umockdev_missing

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
MARK = re.compile(r"^<!-- shell-check:(.*)-->\s*$")
BLOCK_TIMEOUT_S = 240.0
KEYS = frozenset({"expect", "exit", "file", "lines", "sub", "needs", "skip"})


@dataclass
class ShellBlock:
    doc: str
    line: int  # of the opening fence, 1-based
    text: str
    expect: list[str] = field(default_factory=list)
    files: list[str] = field(default_factory=list)
    needs: list[str] = field(default_factory=list)
    subs: list[tuple[str, str]] = field(default_factory=list)
    exit: int = 0
    lines: tuple[int, int] | None = None
    skip: str | None = None

    @property
    def id(self) -> str:
        return f"{self.doc}:{self.line}"

    def commands(self) -> list[str]:
        """The block's commands: continued lines joined, blank and comment lines left out."""
        out: list[str] = []
        pending = ""
        for raw in self.text.splitlines():
            pending += raw
            if pending.endswith("\\"):  # bash joins it with the next line
                pending += "\n"
                continue
            if pending.strip() and not pending.lstrip().startswith("#"):
                out.append(pending)
            pending = ""
        return out

    def script(self) -> str:
        commands = self.commands()
        if self.lines is not None:
            first, last = self.lines
            if not 1 <= first <= last <= len(commands):
                raise ValueError(f"lines={first}-{last}, but the block has {len(commands)} commands")
            commands = commands[first - 1:last]
        text = "\n".join(commands) + "\n"
        for old, new in self.subs:
            if old not in text:
                raise ValueError(f"sub: {old!r} is not in the block")
            text = text.replace(old, new)
        return text


def parse_mark(body: str, block: ShellBlock) -> ShellBlock:
    """Fill ``block`` from the comment's words; a bad word raises ValueError naming it."""
    for word in shlex.split(body):
        key, eq, value = word.partition("=")
        if not eq or key not in KEYS:
            raise ValueError(f"{word!r}: not KEY=VALUE with KEY one of {', '.join(sorted(KEYS))}")
        if key == "expect":
            block.expect.append(value)
        elif key == "file":
            block.files.append(value)
        elif key == "needs":
            block.needs.append(value)
        elif key == "skip":
            block.skip = value
        elif key == "exit":
            block.exit = int(value)
        elif key == "lines":
            first, _, last = value.partition("-")
            block.lines = (int(first), int(last or first))
        else:
            old, arrow, new = value.partition("=>")
            if not arrow:
                raise ValueError(f"sub={value!r}: not OLD=>NEW")
            block.subs.append((old, new))
    return block


def shell_blocks(path: Path, problems: list[str]) -> list[ShellBlock]:
    """The fenced sh blocks of one Markdown file, each with its shell-check comment; a block
    without one, or with a bad one, is left out and named in ``problems``."""
    lines = path.read_text(encoding="utf-8").splitlines()
    doc = str(path.relative_to(ROOT))
    out: list[ShellBlock] = []
    i = 0
    while i < len(lines):
        fence = lines[i].strip()
        if not fence.startswith("```"):
            i += 1
            continue
        end = next(j for j in range(i + 1, len(lines)) if lines[j].strip().startswith("```"))
        if fence in ("```sh", "```shell", "```bash"):
            block = ShellBlock(doc, i + 1, "\n".join(lines[i + 1:end]))
            mark = MARK.match(lines[i - 1]) if i > 0 else None
            if mark is None:
                problems.append(f"{block.id}: a shell block without a shell-check comment above it")
            else:
                try:
                    out.append(parse_mark(mark.group(1), block))
                except ValueError as e:
                    problems.append(f"{block.id}: {e}")
        i = end + 1
    return out


PROBLEMS: list[str] = []
ALL_BLOCKS = [b for doc in DOCS for b in shell_blocks(doc, PROBLEMS)]


def test_the_docs_have_shell_blocks_and_each_is_checked_or_says_why_not():
    assert PROBLEMS == []
    run = [b for b in ALL_BLOCKS if b.skip is None]
    assert len(run) >= 8, [b.id for b in run]
    for b in ALL_BLOCKS:
        assert b.skip is None or b.skip.strip(), b.id
        assert b.skip is not None or b.expect or b.files, f"{b.id}: runs, but checks nothing it shows"


@pytest.mark.parametrize(("body", "wanted"), [
    ('expect="a b" expect=c exit=4', {"expect": ["a b", "c"], "exit": 4}),
    ("lines=2", {"lines": (2, 2)}),
    ("lines=1-3 needs=devnode needs=tshark", {"lines": (1, 3), "needs": ["devnode", "tshark"]}),
    ('sub="x.toml=>y.toml" file=out.png', {"subs": [("x.toml", "y.toml")], "files": ["out.png"]}),
    ('skip="a synopsis"', {"skip": "a synopsis"}),
])
def test_marks_parse(body, wanted):
    block = parse_mark(body, ShellBlock("d.md", 1, "true"))
    for key, value in wanted.items():
        assert getattr(block, key) == value


@pytest.mark.parametrize(("body", "message"), [
    ("expects=x", "'expects=x': not KEY=VALUE"),
    ("exit", "'exit': not KEY=VALUE"),
    ('sub="abc"', "sub='abc': not OLD=>NEW"),
    ('expect="unclosed', "No closing quotation"),
])
def test_bad_marks_are_named(body, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        parse_mark(body, ShellBlock("d.md", 1, "true"))


def test_commands_join_continued_lines_and_drop_comments():
    block = ShellBlock("d.md", 1, "# a comment\nrobot-emu run \\\n   --seed 3   # why\n\nls\n")
    assert block.commands() == ["robot-emu run \\\n   --seed 3   # why", "ls"]
    block.lines = (2, 2)
    assert block.script() == "ls\n"
    block.lines = (2, 3)
    with pytest.raises(ValueError, match="the block has 2 commands"):
        block.script()


def _missing(needs: list[str]) -> str | None:
    for need in needs:
        if need == "devnode":
            reason = umockdev_missing()
            if reason:
                return reason
        elif shutil.which(need) is None:
            return f"{need} not installed (.ci/run installs it)"
    return None


@pytest.mark.timeout(BLOCK_TIMEOUT_S + 60)
@pytest.mark.parametrize("block", [b for b in ALL_BLOCKS if b.skip is None], ids=lambda b: b.id)
def test_shell_block_shows_what_its_doc_says(block: ShellBlock, tmp_path: Path):
    missing = _missing(block.needs)
    if missing:
        pytest.skip(missing)
    for name in ("docs", "emulator", "host", "tests"):
        (tmp_path / name).symlink_to(ROOT / name)
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
           "MPLBACKEND": "Agg", "COLUMNS": "200"}
    done = subprocess.run(["bash", "-c", block.script()], cwd=tmp_path, env=env, text=True,
                          capture_output=True, timeout=BLOCK_TIMEOUT_S, stdin=subprocess.DEVNULL)
    output = done.stdout + done.stderr
    assert done.returncode == block.exit, output
    for text in block.expect:
        assert text in output, f"{block.id} promised {text!r}; it printed:\n{output}"
    for name in block.files:
        assert (tmp_path / name).is_file(), f"{block.id} promised {name}; it printed:\n{output}"
    assert "Traceback" not in output, output
