"""Campaigns: many seeded runs of the host on the emulated robot, on Dask, into Parquet.

``robot-emu campaign SPEC.toml --out R.parquet`` (docs/campaigns.md). The pieces, each
with one job: ``spec`` (the TOML spec, validated up front), ``jobs`` (one run on a
worker, and the row it gives), ``columns`` (the result table's columns, declared once),
``engine`` (Executor-shaped engines: Dask, a process pool), ``runner`` (submit, collect,
resume), ``store`` (the Parquet file and its journal of parts), ``report`` (tables and
plots of a results file). This is the top layer: it drives the host against the emulator.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from emulator.campaign.runner import CampaignSummary, run_campaign
    from emulator.campaign.spec import CampaignSpec, SpecError, load_spec, spec_from_dict
    from emulator.campaign.store import read_results

# resolved on first use, so `robot-emu --help` / `run` start without pyarrow and Dask
_WHERE = {"CampaignSummary": "runner", "run_campaign": "runner", "CampaignSpec": "spec",
          "SpecError": "spec", "load_spec": "spec", "spec_from_dict": "spec",
          "read_results": "store"}

__all__ = ["CampaignSpec", "CampaignSummary", "SpecError", "load_spec", "read_results",
           "run_campaign", "spec_from_dict"]


def __getattr__(name: str) -> Any:
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module 'emulator.campaign' has no attribute {name!r}")
    return getattr(importlib.import_module(f"emulator.campaign.{where}"), name)
