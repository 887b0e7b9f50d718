"""emulator.aio: asyncio on the emulated robot's virtual clock."""

from __future__ import annotations

import asyncio
import io
import selectors

import pytest

import emulator.aio
from emulator import Emulator
from emulator.aio import VirtualTimeDeadlock, VirtualTimeLoop, run
from emulator.capture import PcapCapture
from host.aio import (
    AsyncBatteryMonitor,
    AsyncMotorController,
    AsyncProtocolClient,
    AsyncSensorModule,
)


@pytest.fixture
def real_waits(monkeypatch: pytest.MonkeyPatch) -> list[float | None]:
    """The timeout of every select() the loops made on the real selector under them: a
    loop that waits on the wall clock shows a timeout above 0 (None: waits for I/O)."""
    waits: list[float | None] = []

    class Recording(selectors.DefaultSelector):
        def select(self, timeout: float | None = None) -> list[tuple[selectors.SelectorKey, int]]:
            waits.append(timeout)
            return super().select(timeout)

    monkeypatch.setattr(emulator.aio.selectors, "DefaultSelector", Recording)
    return waits


@pytest.mark.timeout(120)
def test_a_60_s_sleep_is_60_s_of_robot_time(real_waits: list[float | None]) -> None:
    emu = Emulator(seed=1)

    async def main() -> tuple[float, float, int]:
        loop = asyncio.get_running_loop()
        motor = AsyncMotorController(AsyncProtocolClient(emu.bus, 0x10))
        await asyncio.sleep(0.3)  # boot
        up0 = (await motor.status()).uptime_ms
        t0 = loop.time()
        await asyncio.sleep(60.0)
        return t0, loop.time(), (await motor.status()).uptime_ms - up0

    t0, t1, uptime_ms = run(main(), emu)
    assert t1 - t0 == pytest.approx(60.0, abs=1e-6)
    assert emu.clock.now() == pytest.approx(t1, abs=0.01)
    # the firmware's own clock ran: its uptime moved the 60 s (and the wire time of one call)
    assert 60_000 <= uptime_ms <= 60_010
    # the loop never waited on the wall clock: each look at the real selector was a poll
    assert real_waits and set(real_waits) == {0}


@pytest.mark.timeout(60)
def test_pure_virtual_time_an_hour_takes_no_wall_time(real_waits: list[float | None]) -> None:
    async def main() -> float:
        await asyncio.sleep(3600.0)
        return asyncio.get_running_loop().time()

    assert run(main()) == 3600.0
    assert real_waits and set(real_waits) == {0}  # the hour passed without a wait


def test_two_periodic_tasks_interleave_as_their_virtual_times_say() -> None:
    emu = Emulator(seed=2)
    log: list[tuple[str, float]] = []

    async def periodic(name: str, period_s: float, client: AsyncProtocolClient, until_s: float) -> None:
        loop = asyncio.get_running_loop()
        k = 1
        while k * period_s < until_s:
            await asyncio.sleep(k * period_s - loop.time())  # a fixed grid, as a control loop keeps
            log.append((name, loop.time()))
            await client.call("GET_STATUS")  # takes wire time; the grid does not drift
            k += 1

    async def main() -> None:
        await asyncio.gather(
            periodic("motor", 0.25, AsyncProtocolClient(emu.bus, 0x10), 1.9),
            periodic("sensor", 0.4, AsyncProtocolClient(emu.bus, 0x11), 1.9),
        )

    run(main(), emu)
    expected = sorted([("motor", 0.25 * k) for k in range(1, 8)] + [("sensor", 0.4 * k) for k in range(1, 5)],
                      key=lambda e: e[1])
    assert [name for name, _ in log] == [name for name, _ in expected]
    assert [t for _, t in log] == pytest.approx([t for _, t in expected], abs=1e-9)


def test_timeouts_fire_in_virtual_time() -> None:
    async def main() -> list[float]:
        loop = asyncio.get_running_loop()
        seen = []
        with pytest.raises(TimeoutError):
            await asyncio.wait_for(asyncio.sleep(10.0), timeout=2.5)
        seen.append(loop.time())
        with pytest.raises(TimeoutError):
            async with asyncio.timeout(1.0):
                await asyncio.sleep(100.0)
        seen.append(loop.time())
        fired = loop.create_future()
        loop.call_at(10.0, lambda: fired.set_result(loop.time()))
        seen.append(await fired)
        return seen

    assert run(main(), Emulator(seed=0)) == pytest.approx([2.5, 3.5, 10.0], abs=1e-9)


async def _mission(emu: Emulator) -> list[object]:
    """Three tasks on one bus: encoders at 100 Hz, IMU at 50 Hz, battery at 2 Hz, 2 s."""
    motor = AsyncMotorController(AsyncProtocolClient(emu.bus, 0x10))
    sensors = AsyncSensorModule(AsyncProtocolClient(emu.bus, 0x11))
    battery = AsyncBatteryMonitor(emu.bus)
    await asyncio.sleep(0.3)
    await motor.start()
    await sensors.start()
    out: list[object] = []

    async def every(period_s: float, read) -> None:  # type: ignore[no-untyped-def]
        loop = asyncio.get_running_loop()
        t = loop.time()
        while t < 2.3:
            out.append(await read())
            t += period_s
            await asyncio.sleep(t - loop.time())

    await motor.set_speed([150, 150, 150, 150])
    await asyncio.gather(every(0.01, motor.read_encoders), every(0.02, sensors.imu_raw),
                         every(0.5, battery.read))
    await motor.coast()
    return out


def test_two_runs_with_one_seed_give_identical_bus_traffic() -> None:
    captures = []
    results = []
    for _ in range(2):
        emu = Emulator(seed=4)
        buf = io.BytesIO()
        cap = PcapCapture(buf).attach(emu.i2c)
        results.append(run(_mission(emu), emu))
        cap.close()
        captures.append(buf.getvalue())
    assert len(results[0]) > 300 and len(captures[0]) > 15_000  # the run really talked
    assert captures[0] == captures[1]
    assert results[0] == results[1]


def test_an_exception_in_a_task_propagates_as_in_asyncio_run() -> None:
    cancelled = []

    async def bystander() -> None:
        try:
            await asyncio.sleep(1000.0)
        except asyncio.CancelledError:
            cancelled.append(asyncio.get_running_loop().time())
            raise

    async def failing() -> None:
        await asyncio.sleep(1.5)
        raise ValueError("motor task failed")

    async def main() -> None:
        asyncio.get_running_loop().create_task(bystander())
        await asyncio.gather(failing(), asyncio.sleep(5.0))

    with pytest.raises(ValueError, match="motor task failed"):
        run(main(), Emulator(seed=0))
    assert cancelled == [pytest.approx(1.5)]  # the runner cancelled what was left, at once


def test_waiting_on_nothing_is_a_deadlock_not_a_hang() -> None:
    async def main() -> None:
        await asyncio.get_running_loop().create_future()  # nobody will ever set it

    with pytest.raises(VirtualTimeDeadlock, match="nothing is scheduled"):
        run(main())


def test_threads_still_work() -> None:
    async def main() -> int:
        await asyncio.sleep(2.0)
        return await asyncio.to_thread(lambda: 41) + 1

    assert run(main()) == 42


def test_attach_refuses_an_emulator_behind_the_loop() -> None:
    loop = VirtualTimeLoop()
    try:
        loop.run_until_complete(asyncio.sleep(1.0))
        with pytest.raises(ValueError, match="behind the loop"):
            loop.attach(Emulator(seed=0))
        emu = Emulator(seed=0)
        emu.run_for(2.0)
        loop.attach(emu)
        assert loop.time() == 2.0
    finally:
        loop.close()
