"""pytest plugin: fixtures that hand users' tests an emulated robot.

Registered through the ``pytest11`` entry point, so installing robot-fil is
enough::

    @pytest.mark.robot_scenario("my_robot.toml", seed=3)
    def test_my_driver(emulated_robot, robot_bus):
        ...

``emulated_robot`` is a seeded ``Emulator`` (default scenario unless the
marker names one); ``robot_bus`` is its smbus2-compatible bus. The marker's
scenario is a TOML file (relative to the test file), a bundled scenario by name
(``"default"``, ``"undervoltage"``, ``"v2"``: ``emulator/scenarios/``) or a dict.
``emulated_robot_factory`` builds a fresh one per call (with faults: property tests).

Async tests (pytest-asyncio, strict mode) run in the robot's virtual time when
they use ``virtual_robot`` (or a fixture built on it: ``motor_client``,
``sensor_client``)::

    @pytest.mark.asyncio
    async def test_my_task(virtual_robot, motor_client):
        await asyncio.sleep(0.3)        # 0.3 s of robot time, no wall time
        ...

For such a test the plugin's ``pytest_asyncio_loop_factories`` hook makes the
test's loop an ``emulator.aio.VirtualTimeLoop``; ``virtual_robot`` puts
``emulated_robot`` on it (so the marker works as for sync tests). The loop
must be function-scoped (pytest-asyncio's default): every test has a robot of
its own, whose time starts at 0. Other async tests get an ordinary loop.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import pytest

MARKER = "robot_scenario"
VIRTUAL_TIME_FIXTURES = frozenset({"virtual_robot", "motor_client", "sensor_client"})
MOTOR_ADDRESS = 0x10
SENSOR_ADDRESS = 0x11


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        f"{MARKER}(scenario=None, seed=0): build the emulated_robot fixture from this scenario "
        "file (relative to the test file), bundled scenario name ('default', 'undervoltage', "
        "'v2') or dict, with this seed",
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
        if isinstance(scenario, (str, Path)):
            scenario = _scenario_file(scenario, request.path.parent)
    return Emulator(scenario=scenario, seed=seed)


def _scenario_file(scenario: str | Path, test_dir: Path) -> Path:
    """The marker's scenario: a file (relative to the test's folder), else a bundled name."""
    from emulator.scenarios import bundled_names, bundled_path

    path = test_dir / scenario  # an absolute ``scenario`` stays itself
    if path.exists():
        return path
    bundled = bundled_path(str(scenario))
    if bundled is not None:
        return bundled
    pytest.fail(f"{MARKER}({str(scenario)!r}): no such file ({path}) and no bundled scenario of "
                f"that name (bundled: {', '.join(bundled_names())})", pytrace=False)


@pytest.fixture
def robot_bus(emulated_robot: Any) -> Any:
    return emulated_robot.bus


@pytest.fixture(scope="session")
def emulated_robot_factory() -> Callable[..., Any]:
    """``emulated_robot_factory(scenario=None, seed=0, faults=())``: a fresh Emulator with
    those faults applied, one per call. Session-scoped, so a Hypothesis test can build a
    robot per example (``emulator.strategies``; docs/explore.md)."""
    from emulator import Emulator

    def make(scenario: Any = None, seed: int = 0, faults: Any = ()) -> Any:
        emu = Emulator(scenario=scenario, seed=seed)
        for kind, params in faults:
            emu.faults.apply(kind, params)
        return emu

    return make


# -- virtual time for async tests ------------------------------------------------------
def _default_loop() -> asyncio.AbstractEventLoop:
    return asyncio.get_event_loop_policy().new_event_loop()


@pytest.hookimpl(optionalhook=True, trylast=True)
def pytest_asyncio_loop_factories(
    config: pytest.Config, item: pytest.Item
) -> Mapping[str, Callable[[], asyncio.AbstractEventLoop]]:
    # pytest-asyncio asks every async test once a plug-in implements this hook, so tests
    # that do not use the robot get the loop they would have had without us
    if VIRTUAL_TIME_FIXTURES.intersection(getattr(item, "fixturenames", ())):
        from emulator.aio import VirtualTimeLoop

        return {"robot_virtual_time": VirtualTimeLoop}
    return {"asyncio": _default_loop}


try:
    import pytest_asyncio
except ImportError:  # pragma: no cover - the async fixtures need pytest-asyncio
    HAVE_PYTEST_ASYNCIO = False
else:
    HAVE_PYTEST_ASYNCIO = True

if HAVE_PYTEST_ASYNCIO:

    @pytest_asyncio.fixture(loop_scope="function")
    async def virtual_robot(emulated_robot: Any) -> Any:
        """``emulated_robot``, with the test's event loop running on its clock."""
        from emulator.aio import VirtualTimeLoop

        loop = asyncio.get_running_loop()
        if not isinstance(loop, VirtualTimeLoop):
            pytest.fail(
                f"virtual_robot needs the test's loop to be a VirtualTimeLoop, got "
                f"{type(loop).__name__}: another pytest_asyncio_loop_factories hook chose it",
                pytrace=False,
            )
        loop.attach(emulated_robot)
        return emulated_robot

    @pytest.fixture
    def motor_client(virtual_robot: Any) -> Any:
        """An ``AsyncProtocolClient`` for the motor controller (0x10)."""
        from host.aio import AsyncProtocolClient

        return AsyncProtocolClient(virtual_robot.bus, MOTOR_ADDRESS)

    @pytest.fixture
    def sensor_client(virtual_robot: Any) -> Any:
        """An ``AsyncProtocolClient`` for the sensor module (0x11)."""
        from host.aio import AsyncProtocolClient

        return AsyncProtocolClient(virtual_robot.bus, SENSOR_ADDRESS)
