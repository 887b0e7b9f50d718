"""LD_PRELOAD setup for client programs, including the ``__read_chk`` wrapper.

umockdev 0.17 wraps ``read`` but not ``__read_chk``, the entry point that
``read()`` compiles to under ``-D_FORTIFY_SOURCE``; such a program would read
umockdev's placeholder file instead of talking to the handler. A tiny library
that defines ``__read_chk`` as a bounds check plus a call to ``read`` (which
then resolves to umockdev's wrapper) fixes it. It is built with gcc on first
use into the user's cache directory, keyed by a hash of its source, so an
edited source is rebuilt and parallel users never race on one file.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

UMOCKDEV_PRELOAD = "libumockdev-preload.so.0"

READ_CHK_SOURCE = r"""/* robot-fil: forward fortified read() to read(), so umockdev's read wrapper sees it. */
#define _GNU_SOURCE
#include <stddef.h>
#include <sys/types.h>
#include <unistd.h>

extern void __chk_fail(void) __attribute__((noreturn));

ssize_t __read_chk(int fd, void *buf, size_t nbytes, size_t buflen)
{
    if (nbytes > buflen)
        __chk_fail();
    return read(fd, buf, nbytes);
}
"""


class PreloadError(RuntimeError):
    """The preload wrapper could not be built (no gcc, compile error)."""


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "robot-fil"


def read_chk_library(directory: Path | None = None) -> Path:
    """Path of the built ``__read_chk`` wrapper, building it first if needed."""
    digest = hashlib.sha256(READ_CHK_SOURCE.encode()).hexdigest()[:12]
    out_dir = directory if directory is not None else cache_dir()
    lib = out_dir / f"libreadchk-{digest}.so"
    if lib.exists():
        return lib
    cc = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if cc is None:
        raise PreloadError("gcc is needed to build the __read_chk preload wrapper (apt-get install gcc)")
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out_dir) as tmp:
        src = Path(tmp) / "readchk.c"
        src.write_text(READ_CHK_SOURCE)
        tmp_lib = Path(tmp) / lib.name
        proc = subprocess.run(
            [cc, "-shared", "-fPIC", "-O2", "-o", str(tmp_lib), str(src)],
            capture_output=True, text=True, check=False,
        )
        if proc.returncode != 0:
            raise PreloadError(f"building the __read_chk wrapper failed:\n{proc.stderr}")
        os.replace(tmp_lib, lib)  # atomic: a concurrent builder just replaces an identical file
    return lib


def client_preload(existing: str | None = None) -> str:
    """LD_PRELOAD value for a client: the wrapper first, then umockdev, then what was there."""
    parts = [str(read_chk_library()), UMOCKDEV_PRELOAD]
    if existing:
        parts.extend(p for p in existing.replace(":", " ").split() if p not in parts)
    return " ".join(parts)
