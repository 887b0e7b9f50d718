"""pytest plugin: fixtures that hand users' tests an emulated robot.

Registered through the ``pytest11`` entry point, so installing robot-fil is
enough::

    @pytest.mark.robot_scenario("my_robot.toml", seed=3)
    def test_my_driver(emulated_robot, robot_bus):
        ...

``emulated_robot`` is a seeded ``Emulator`` (default scenario unless the
marker names one); ``robot_bus`` is its smbus2-compatible bus.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

MARKER = "robot_scenario"


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        f"{MARKER}(scenario=None, seed=0): build the emulated_robot fixture from this scenario "
        "file or dict, with this seed",
    )


@pytest.fixture
def emulated_robot(request: pytest.FixtureRequest) -> Any:
    from emulator import Emulator  # imported here so collecting a project does not build one

    marker = request.node.get_closest_marker(MARKER)
    scenario: Any = None
    seed = 0
    if marker is not None:
        if marker.args:
            scenario = marker.args[0]
        scenario = marker.kwargs.get("scenario", scenario)
        seed = marker.kwargs.get("seed", seed)
        if isinstance(scenario, (str, Path)) and not Path(scenario).is_absolute():
            scenario = request.path.parent / scenario  # relative to the test file
    return Emulator(scenario=scenario, seed=seed)


@pytest.fixture
def robot_bus(emulated_robot: Any) -> Any:
    return emulated_robot.bus
