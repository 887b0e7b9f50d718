"""host.aio against the motor-controller firmware model: the sync link's rules, awaited.

The rig is test_link's (one motor controller on a bus, faults through the taps);
the loop is a VirtualTimeLoop on the rig's clock.
"""

from __future__ import annotations

import asyncio
import ctypes
import io
from collections.abc import Coroutine
from typing import Any, TypeVar

import pytest
from smbus2.smbus2 import I2C_M_RD

import protocol
from emulator.aio import VirtualTimeLoop
from emulator.capture import PcapCapture
from host.aio import AsyncMotorController, AsyncProtocolClient
from host.link import ModuleError, NoAcknowledge, ProtocolClient, RetriesExhausted
from tests.host.test_link import ADDR, Rig

T = TypeVar("T")


def run(rig: Rig, coro: Coroutine[Any, Any, T]) -> T:
    loop = VirtualTimeLoop(clock=rig.clock)
    try:
        return loop.run_until_complete(coro)
    finally:
        loop.close()


@pytest.fixture
def rig() -> Rig:
    return Rig()


def _traffic(client_kind: str, faults: list[tuple[str, dict[str, Any]]]) -> tuple[bytes, dict[str, Any]]:
    rig = Rig()
    for kind, kw in faults:
        getattr(rig.faults, kind)(**kw)
    buf = io.BytesIO()
    cap = PcapCapture(buf).attach(rig.i2c)
    calls: list[tuple[str, dict[str, Any]]] = [
        ("SET_WATCHDOG", {"timeout_ms": 900}), ("GET_ENCODERS", {}), ("SET_PID", {"wheel": 1, "kp": 300, "ki": 2, "kd": 0}),
        ("GET_PID", {"wheel": 1}), ("GET_STATUS", {}),
    ] * 20
    outcomes: list[Any] = []
    if client_kind == "sync":
        client: Any = ProtocolClient(rig.bus, ADDR, rig.clock, version=1)
        for name, fields in calls:
            try:
                outcomes.append(client.call(name, **fields))
            except (ModuleError, RetriesExhausted, NoAcknowledge) as exc:
                outcomes.append(type(exc).__name__)
    else:
        client = AsyncProtocolClient(rig.bus, ADDR, version=1)

        async def main() -> None:
            for name, fields in calls:
                try:
                    outcomes.append(await client.call(name, **fields))
                except (ModuleError, RetriesExhausted, NoAcknowledge) as exc:
                    outcomes.append(type(exc).__name__)

        run(rig, main())
    cap.close()
    return buf.getvalue(), {"outcomes": outcomes, "stats": client.stats.as_dict()}


FAULTS = {
    "none": [],
    "corrupt": [("corrupt", {"address": ADDR, "direction": "response", "rate": 0.2, "bits": 1}),
                ("corrupt", {"address": ADDR, "direction": "request", "rate": 0.2, "bits": 1})],
    "nack": [("nack", {"address": ADDR, "start_s": 0.07, "duration_s": 0.003})],
    "slow_module": [("slow_module", {"module": "motor", "factor": 8.0, "at_s": 0.06})],
    "reset_module": [("reset_module", {"module": "motor", "at_s": 0.08})],
}

EXERCISES = {"none": ["ok"], "corrupt": ["rereads", "resends"], "nack": ["nacks", "ok"],
             "slow_module": ["busy_retries"], "reset_module": ["nacks"]}


@pytest.mark.parametrize("fault", FAULTS)
def test_async_and_sync_clients_put_the_same_bytes_on_the_bus(fault: str) -> None:
    # the rules are written once: same faults, same seed -> same traffic, outcomes, counters
    sync_bytes, sync_result = _traffic("sync", FAULTS[fault])
    async_bytes, async_result = _traffic("async", FAULTS[fault])
    assert async_result == sync_result
    assert async_bytes == sync_bytes
    stats = async_result["stats"]
    for counter in EXERCISES[fault]:
        assert stats[counter] > 0, counter  # the fault really hit the rule it is meant for
    # every call ends one way (docs/host.md): answered, not acknowledged, an error, given up
    assert stats["ok"] + stats["nacks"] + stats["module_errors"] + stats["exhausted"] == stats["calls"]


def test_async_client_rereads_and_resends_through_corruption(rig: Rig) -> None:
    rig.faults.corrupt(ADDR, direction="response", rate=0.3, bits=1)
    rig.faults.corrupt(ADDR, direction="request", rate=0.3, bits=1)
    client = AsyncProtocolClient(rig.bus, ADDR, version=1, max_rereads=20, max_resends=20)

    async def main() -> None:
        for i in range(30):
            await client.call("SET_PID", wheel=i % 4, kp=256 + i, ki=0, kd=0)
            assert await client.call("GET_PID", wheel=i % 4) == {"kp": 256 + i, "ki": 0, "kd": 0}

    run(rig, main())
    s = client.stats
    assert s.rereads > 0 and s.resends > 0
    assert (s.module_errors, s.exhausted) == (0, 0)


def test_async_client_retries_busy_while_other_tasks_run(rig: Rig) -> None:
    rig.faults.slow_module("motor", factor=30.0, at_s=rig.clock.now())
    client = AsyncProtocolClient(rig.bus, ADDR, version=1, max_busy_retries=100)
    ticks: list[float] = []

    async def ticker() -> None:
        loop = asyncio.get_running_loop()
        for _ in range(20):
            ticks.append(loop.time())
            await asyncio.sleep(0.0002)

    async def main() -> dict[str, Any]:
        t = asyncio.get_running_loop().create_task(ticker())
        r = await client.call("IDENTIFY")
        await t
        return r

    assert run(rig, main())["module"] == ord("M")
    assert client.stats.busy_retries > 0
    assert len(ticks) == 20


def test_async_client_nack_and_reboot_are_recovered(rig: Rig) -> None:
    motor = AsyncMotorController(AsyncProtocolClient(rig.bus, ADDR, version=1), watchdog_ms=1500)

    async def main() -> int:
        await motor.start()
        rig.faults.reset_module("motor", at_s=rig.clock.now() + 0.2)
        nacks = 0
        for _ in range(60):
            try:
                await motor.set_speed([100, 100, 100, 100])
                await motor.read_encoders()
            except NoAcknowledge:
                nacks += 1
            await asyncio.sleep(0.01)
        return nacks

    assert run(rig, main()) > 0
    assert motor.reboots == motor.epoch == 1
    assert rig.fw.watchdog_ms == 1500  # re-initialised after the reboot


def test_exchanges_of_one_client_do_not_interleave(rig: Rig) -> None:
    client = AsyncProtocolClient(rig.bus, ADDR, version=1)

    async def main() -> list[Any]:
        return await asyncio.gather(*(client.call("GET_PID", wheel=w) for w in range(4)),
                                    client.call("IDENTIFY"), client.call("GET_ENCODERS"))

    results = run(rig, main())
    assert results[4]["module"] == ord("M") and "counts" in results[5]
    assert client.stats.rereads == client.stats.resends == 0


def test_the_client_reports_its_rules_counters_and_version(rig: Rig) -> None:
    """The async client holds a LinkRules: its address, counters and discovered version."""
    client = AsyncProtocolClient(rig.bus, ADDR)
    assert client.address == ADDR and client.version is None
    run(rig, client.call("IDENTIFY"))
    assert client.version == 1 and client.stats is client.rules.stats
    assert client.stats.calls == client.stats.ok == client.stats.discoveries == 1


class _InstantBus:
    """A bus that answers every read at once with one fixed frame, as a fast device would."""

    def __init__(self, frame: bytes) -> None:
        self.frame = frame
        self.transactions = 0

    def i2c_rdwr(self, *msgs: Any) -> None:
        self.transactions += 1
        for m in msgs:
            if m.flags & I2C_M_RD:
                ctypes.memmove(m.buf, self.frame, len(self.frame))

    def close(self) -> None:
        pass


@pytest.mark.parametrize(("offload", "spin_below_s"), [(False, 0.0), (True, 0.0), (False, 0.002)])
def test_async_client_in_a_normal_event_loop(offload: bool, spin_below_s: float) -> None:
    # the real robot: asyncio.run, real sleeps, a blocking bus (inline or in a thread)
    bus = _InstantBus(protocol.response("GET_ENCODERS", timestamp_ms=7, counts=[1, 2, 3, 4]))
    client = AsyncProtocolClient(bus, ADDR, version=1, offload=offload, spin_below_s=spin_below_s)

    async def main() -> tuple[list[dict[str, Any]], float]:
        loop = asyncio.get_running_loop()
        t0 = loop.time()
        results = [await client.call("GET_ENCODERS") for _ in range(3)]
        return results, loop.time() - t0

    results, elapsed_s = asyncio.run(main())
    assert [r["counts"] for r in results] == [[1, 2, 3, 4]] * 3
    assert bus.transactions == 6
    assert elapsed_s >= 3 * protocol.command("GET_ENCODERS").ready_time_s  # each wait was waited


def test_a_task_cancelled_mid_exchange_leaves_the_client_usable(rig: Rig) -> None:
    client = AsyncProtocolClient(rig.bus, ADDR, version=1)

    async def main() -> dict[str, Any]:
        task = asyncio.get_running_loop().create_task(client.call("GET_STATUS"))
        await asyncio.sleep(10e-6)  # the request is out, the ready wait has begun
        task.cancel()
        with pytest.raises(asyncio.CancelledError):
            await task
        return await client.call("GET_PID", wheel=2)  # a fresh exchange, not the old one's read

    assert set(run(rig, main())) == {"kp", "ki", "kd"}


def test_sync_client_recovers_from_a_bad_field_and_an_error() -> None:
    rig = Rig()
    client = ProtocolClient(rig.bus, ADDR, rig.clock, version=1)
    with pytest.raises(ValueError):
        client.call("SET_WATCHDOG", timeout_ms=-5)
    with pytest.raises(ModuleError):
        client.call("GET_IMU", unit=0)
    assert client.call("GET_PID", wheel=0).keys() == {"kp", "ki", "kd"}
