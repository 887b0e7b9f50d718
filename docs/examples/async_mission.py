"""An async host program: drive ahead, watch the battery and the proximity sensors.

Three tasks share one event loop (and one bus):

- motion: ramps the four wheels to ``speed_mm_s`` and drives until the encoders
  show ``distance_mm`` (100 Hz: encoders, then SET_SPEED);
- battery: reads the AS1540 at 2 Hz and aborts the mission when the pack falls
  below ``min_pack_v`` (before the 9.3 V cutoff takes the modules' power);
- proximity: reads GET_PROXIMITY at 20 Hz and stops the robot when a sensor's
  count passes ``stop_count`` (something close ahead).

The first task to finish decides the outcome; the others are cancelled and
the robot is stopped (BRAKE, then COAST) whatever happened. The mission
code imports nothing of the emulator: on the robot it runs over
``smbus2.SMBus(1)`` in ``asyncio.run``.

    python docs/examples/async_mission.py                      # emulated, in virtual time
    python docs/examples/async_mission.py --pack-sag 4         # pack sags below 10 V after 4 s
    python docs/examples/async_mission.py --bus 1              # the real robot
    robot-emu exec -- python docs/examples/async_mission.py --bus 1   # an emulated /dev/i2c-1
"""

from __future__ import annotations

import argparse
import asyncio
import json
from dataclasses import asdict, dataclass
from typing import Any

from host.aio import (
    AsyncBatteryMonitor,
    AsyncMotorController,
    AsyncProtocolClient,
    AsyncSensorModule,
)
from host.link import LinkError
from host.robot_constants import MM_PER_COUNT, MOTOR_ADDRESS, SENSOR_ADDRESS

ACCEL_MM_S2 = 250.0
LOOP_S = 0.01


@dataclass
class Outcome:
    outcome: str  # "completed" or "aborted"
    reason: str | None
    t_s: float
    distance_mm: float
    pack_v: float | None


class MissionAborted(Exception):
    pass


async def motion(motor: AsyncMotorController, distance_mm: float, speed_mm_s: float,
                 progress: dict[str, float]) -> str:
    loop = asyncio.get_running_loop()
    start = await motor.read_encoders()
    t = t0 = loop.time()
    while True:
        r = await motor.read_encoders()
        if r.epoch != start.epoch:
            raise MissionAborted("motor controller rebooted mid-run")
        d_mm = sum(c - c0 for c, c0 in zip(r.counts, start.counts, strict=True)) / 4 * MM_PER_COUNT
        progress["distance_mm"] = d_mm
        if d_mm >= distance_mm:
            return f"drove {d_mm:.0f} mm"
        v = min(speed_mm_s, ACCEL_MM_S2 * (loop.time() - t0) + 20.0)
        await motor.set_speed([int(v)] * 4)
        t += LOOP_S
        await asyncio.sleep(max(0.0, t - loop.time()))


async def battery_watch(battery: AsyncBatteryMonitor, min_pack_v: float, progress: dict[str, float]) -> str:
    while True:
        reading = await battery.read()
        progress["pack_v"] = reading.pack_v
        if reading.pack_v < min_pack_v:
            raise MissionAborted(f"undervoltage: pack {reading.pack_v:.2f} V < {min_pack_v} V")
        await asyncio.sleep(0.5)


async def proximity_watch(sensors: AsyncSensorModule, stop_count: int) -> str:
    while True:
        valid, counts = await sensors.proximity()
        near = [c for i, c in enumerate(counts) if valid & (1 << i) and c >= stop_count]
        if near:
            raise MissionAborted(f"obstacle: proximity count {max(near)} >= {stop_count}")
        await asyncio.sleep(0.05)


async def mission(bus: Any, *, distance_mm: float = 3000.0, speed_mm_s: float = 200.0,
                  min_pack_v: float = 10.0, stop_count: int = 2000, budget_s: float = 60.0) -> Outcome:
    """Run the mission on ``bus`` (smbus2-compatible); the robot is stopped at the end."""
    loop = asyncio.get_running_loop()
    motor = AsyncMotorController(AsyncProtocolClient(bus, MOTOR_ADDRESS))
    sensors = AsyncSensorModule(AsyncProtocolClient(bus, SENSOR_ADDRESS))
    battery = AsyncBatteryMonitor(bus)
    progress: dict[str, float] = {"distance_mm": 0.0}
    t0 = loop.time()
    outcome, reason = "completed", None
    try:
        async with asyncio.timeout(budget_s):
            await motor.start()
            await sensors.start()
            tasks = [asyncio.ensure_future(c) for c in (
                motion(motor, distance_mm, speed_mm_s, progress),
                battery_watch(battery, min_pack_v, progress),
                proximity_watch(sensors, stop_count))]
            done, pending = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
            for task in pending:
                task.cancel()
            await asyncio.gather(*pending, return_exceptions=True)
            next(iter(done)).result()  # raises what ended it, if that was not the motion's end
    except MissionAborted as exc:
        outcome, reason = "aborted", str(exc)
    except TimeoutError:
        outcome, reason = "aborted", f"budget of {budget_s} s used up"
    except LinkError as exc:
        outcome, reason = "aborted", f"link: {exc}"
    finally:
        await _stop(motor)
    return Outcome(outcome, reason, round(loop.time() - t0, 6), round(progress["distance_mm"], 1),
                   round(progress["pack_v"], 3) if "pack_v" in progress else None)


async def _stop(motor: AsyncMotorController) -> None:
    for command in (motor.brake, motor.coast):
        try:
            await command()
        except LinkError:
            pass  # the controller's watchdog stops the wheels if it cannot hear us
        await asyncio.sleep(0.2)


def open_bus(bus_no: int) -> Any:
    """``smbus2.SMBus(bus_no)``; a missing or forbidden device node ends the program in one line."""
    from smbus2 import SMBus

    dev = f"/dev/i2c-{bus_no}"
    try:
        return SMBus(bus_no)
    except FileNotFoundError:
        raise SystemExit(f"async_mission: no {dev}: on the robot, enable I2C (the i2c-dev module); "
                         f"here, run it on an emulated one: robot-emu exec -- python "
                         f"docs/examples/async_mission.py --bus {bus_no}, or leave out --bus "
                         "for the emulated robot in virtual time") from None
    except PermissionError:
        raise SystemExit(f"async_mission: permission denied opening {dev} "
                         "(join the 'i2c' group)") from None


def main(argv: list[str] | None = None) -> Outcome:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bus", type=int, help="a real I2C bus number (default: the emulated robot)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scenario", help="emulator scenario file")
    ap.add_argument("--pack-sag", type=float, metavar="T_S",
                    help="emulated pack sags from 11.1 V to 9.5 V over 2 s from T_S on")
    ap.add_argument("--distance-mm", type=float, default=3000.0)
    ap.add_argument("--speed-mm-s", type=float, default=200.0)
    args = ap.parse_args(argv)
    kw = {"distance_mm": args.distance_mm, "speed_mm_s": args.speed_mm_s}
    if args.bus is not None:
        with open_bus(args.bus) as bus:
            result = asyncio.run(mission(bus, **kw))
    else:
        # the thin layer that drives the host against the emulator: only here both meet
        from emulator import Emulator
        from emulator.aio import run

        emu = Emulator(scenario=args.scenario, seed=args.seed)
        if args.pack_sag is not None:
            t = args.pack_sag
            emu.faults.battery_profile([(0.0, 11.1), (t, 11.1), (t + 2.0, 9.5)])
        emu.run_for(0.3)  # the modules boot
        result = run(mission(emu.bus, **kw), emu)
    print(json.dumps(asdict(result)))
    return result


if __name__ == "__main__":
    raise SystemExit(0 if main().outcome == "completed" else 1)
