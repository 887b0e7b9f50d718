"""The scenarios shipped with robot-fil, taken by name: ``default`` (or ``default.toml``) is
``emulator/scenarios/default.toml``."""

from __future__ import annotations

import importlib.resources
from pathlib import Path


def bundled_names() -> list[str]:
    """The names of the shipped scenarios, sorted."""
    files = importlib.resources.files(__name__).iterdir()
    return sorted(f.name.removesuffix(".toml") for f in files if f.name.endswith(".toml"))


def bundled_path(name: str) -> Path | None:
    """The file of the shipped scenario ``name`` (with or without ``.toml``), or None."""
    stem = name.removesuffix(".toml")
    if stem not in bundled_names():
        return None
    return Path(str(importlib.resources.files(__name__).joinpath(f"{stem}.toml")))
