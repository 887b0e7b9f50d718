"""Scenario: every parameter of one emulated robot, as a tree of dataclasses with defaults.

A scenario file is TOML whose tables mirror the tree; anything left out keeps its
default. Each field is declared once with ``param(default, unit=, min=, max=, gt=,
choices=, item=, doc=)`` (emulator/params.py): its type comes from the default, its
bounds from the metadata, and the one loader (``load_scenario``) checks both. An
unknown key, a wrong type or an impossible value raises ``ScenarioError`` naming the key
path (``wheels.diameters_mm[2]``) and the file.

Adding a section: declare its dataclass beside the part that takes it whole (fields with
``param``, from emulator/params.py) and list it in ``Scenario``
(emulator/scenario/sections.py) with ``section(TheParams)``; it is then accepted in
scenario files as ``[name]``. Regenerate docs/scenario.md afterwards (``python
docs/gen_scenario_md.py``); a test fails while it is stale.

Cross-field rules: a section class may define ``check(self) -> None`` that raises
``ParamError(field_name, message)``.
"""

from emulator.params import ParamError, param, section
from emulator.scenario.docs import ParamDoc, iter_params, scenario_markdown
from emulator.scenario.loader import (
    DEFAULT_SCENARIO,
    ScenarioError,
    ScenarioSource,
    build,
    from_dict,
    load_scenario,
)
from emulator.scenario.sections import Scenario

__all__ = [
    "DEFAULT_SCENARIO",
    "ParamDoc",
    "ParamError",
    "Scenario",
    "ScenarioError",
    "ScenarioSource",
    "build",
    "from_dict",
    "iter_params",
    "load_scenario",
    "param",
    "scenario_markdown",
    "section",
]
