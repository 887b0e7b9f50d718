"""Click parameter types shared by the command lines (robot-host, robot-emu)."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import click


class FiniteFloat(click.ParamType):
    """A float that must be finite (click's FloatRange lets NaN through) and in a range."""

    name = "float"

    def __init__(self, min: float | None = None, max: float | None = None, *,
                 min_open: bool = False, max_open: bool = False) -> None:
        self.min, self.max = min, max
        self.min_open, self.max_open = min_open, max_open

    def _range(self) -> str:
        lo = "-inf" if self.min is None else f"{self.min:g}"
        hi = "inf" if self.max is None else f"{self.max:g}"
        return f"{'(' if self.min_open or self.min is None else '['}{lo}, {hi}{')' if self.max_open or self.max is None else ']'}"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> float:
        if isinstance(value, float) and math.isfinite(value):
            v = value
        else:
            try:
                v = float(value)
            except (TypeError, ValueError):
                self.fail(f"{value!r} is not a number", param, ctx)
        if not math.isfinite(v):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        lo_bad = self.min is not None and (v <= self.min if self.min_open else v < self.min)
        hi_bad = self.max is not None and (v >= self.max if self.max_open else v > self.max)
        if lo_bad or hi_bad:
            self.fail(f"{value!r} is not in the range {self._range()}", param, ctx)
        return v

    def __repr__(self) -> str:
        return f"FiniteFloat{self._range()}"


class OutputFile(click.Path):
    """A file the command will write: its directory must exist and the path must not be a
    directory, checked when the command line is read, so a mistake costs no run."""

    def __init__(self) -> None:
        super().__init__(dir_okay=False, path_type=Path)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        path = Path(os.fsdecode(super().convert(value, param, ctx)))
        parent = path.resolve().parent
        if not parent.is_dir():
            # one line, as a failure to write would be (not the usage of a mistyped flag)
            flag = param.opts[0] if param is not None and param.opts else "output"
            raise click.ClickException(f"{flag} {path}: no directory {parent}")
        return path
