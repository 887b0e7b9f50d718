"""Whether this machine can serve an emulated /dev/i2c-1 (umockdev, gcc): the devnode tests
and the docs' devnode shell blocks skip with this reason where it cannot."""

from __future__ import annotations

import shutil


def umockdev_missing() -> str | None:
    """None where umockdev works, else why not (the reason names what to install)."""
    if shutil.which("gcc") is None:
        return "gcc not installed (the __read_chk wrapper is built with it)"
    try:
        from emulator.devnode.server import load_umockdev

        load_umockdev()
    except Exception as e:
        return f"umockdev unavailable: {e}"
    return None
