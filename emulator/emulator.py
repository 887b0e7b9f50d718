"""The assembled robot: one scenario -> clock, host bus, modules, drive train, world, power.

Public API (tests outside the project rely on these names)::

    emu = Emulator(seed=0)                          # embedded default robot and arena
    emu = Emulator(scenario="robot.toml", seed=0)   # or a dict of the same shape
    emu.bus            # smbus2.SMBus-compatible facade on host bus 1
    emu.i2c            # the underlying emulator.bus.I2CBus (taps, pcap, faults)
    emu.clock          # VirtualClock: now(), sleep(dt_s)
    emu.run_for(dt_s)  # == emu.clock.sleep(dt_s)
    emu.truth.pose     # (x_m, y_m, heading_rad)
    emu.power.set_battery_voltage(v)
    emu.gpio           # set(name, on) / get(name) for sensor_power, motor_logic_power, motor_power
    emu.wheels         # the four WheelIO objects, protocol order (LF, LR, RF, RR)
    emu.modules        # name -> attached firmware module
    emu.faults         # fault injection (emulator/faults/, docs/faults.md)
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from emulator.bus import I2CBus
from emulator.chips.as1540 import AS1540
from emulator.clock import PRIORITY_PHYSICS, VirtualClock
from emulator.faults import FaultError, Faults, sensor_module_chips
from emulator.firmware.motor_controller import MotorControllerFirmware
from emulator.firmware.sensor_module import SensorModuleFirmware
from emulator.plant.adc import KinetisADC
from emulator.plant.drivetrain import FORWARD_SHAFT_CW, WHEEL_NAMES, Drivetrain, wheel_positions_m
from emulator.plant.hbridge import BridgePair
from emulator.plant.motor import GearMotor
from emulator.plant.wheel import Wheel, make_wheel
from emulator.power.battery import Battery
from emulator.power.cutoff import UndervoltageCutoff
from emulator.power.gpio import SWITCH_NAMES, EmulatedGPIO
from emulator.power.rails import Power, PoweredModule
from emulator.scenario import Scenario, ScenarioError, load_scenario
from emulator.smbus import SMBus
from emulator.world.arena import Arena, Box
from emulator.world.body import SkidSteerBody, lateral_mu_for_track_factor
from emulator.world.truth import WorldTruth


class Emulator:
    def __init__(
        self,
        scenario: str | Path | Mapping[str, Any] | Scenario | None = None,
        *,
        seed: int | None = None,
        attach_firmware: bool = True,
    ) -> None:
        """``attach_firmware=False`` leaves the bus to the AS1540 alone, so a test can drive
        the plant (``emu.wheels``) without a motor controller overriding its bridges."""
        sc = load_scenario(scenario, seed=seed)
        self.scenario = sc
        self.seed = sc.seed
        self.clock = VirtualClock()
        self.i2c = I2CBus(self.clock, name="i2c-1")
        self.bus = SMBus(self.i2c)

        # -- drive train ----------------------------------------------------------
        m = sc.motor
        cs = sc.current_sensor
        acs_kwargs = {"sensitivity_v_per_a": cs.sensitivity_v_per_a,
                      "gain_error_max": cs.gain_error_max, "offset_sigma_v": cs.offset_sigma_v,
                      "noise_pp_v": cs.noise_pp_v}
        wheels: list[Wheel] = []
        for i, name in enumerate(WHEEL_NAMES):
            wheels.append(make_wheel(
                name, sc.wheels.diameters_mm[i] / 1000.0,
                GearMotor(m, k_cw_ccw=m.k_cw_ccw[i], friction_cw_ccw=m.friction_cw_ccw[i],
                          forward_shaft_cw=FORWARD_SHAFT_CW[i]),
                BridgePair(sc.hbridge),
                self.rng(f"wheel.{name}"), acs712_kwargs=acs_kwargs,
                adc=KinetisADC(sc.mcu_adc.bits, sc.mcu_adc.vref_v),
                counts_per_rev=sc.encoder.counts_per_rev,
                wheel_inertia_kg_m2=sc.wheels.inertia_kg_m2))
        track_m = sc.robot.track_mm / 1000.0
        wheelbase_m = sc.robot.wheelbase_mm / 1000.0
        self.drivetrain = Drivetrain(wheels, track_m, wheelbase_m)
        self.wheels: tuple[Wheel, ...] = self.drivetrain.wheels
        self.plant = self.drivetrain

        # -- world ----------------------------------------------------------------
        t = sc.tyre
        r = sc.robot
        mass = r.mass_kg + r.payload_kg
        self.body = SkidSteerBody(
            wheels, wheel_positions_m(track_m, wheelbase_m),
            mass_kg=mass, yaw_inertia_kg_m2=r.yaw_inertia_kg_m2 * mass / r.mass_kg,
            mu_x=t.mu, mu_y=lateral_mu_for_track_factor(t.effective_track_factor, t.mu, track_m, wheelbase_m),
            slip_stiffness_per_n=t.slip_stiffness_per_n, v_min_m_s=t.v_min_m_s,
            floor_mu_sigma=t.floor_mu_sigma, floor_cell_m=t.floor_cell_mm / 1000.0,
            rng=self.rng("floor"),
            pose=(r.start_x_m, r.start_y_m, math.radians(r.start_heading_deg)),
            gravity_mps2=sc.environment.gravity_mps2)
        a = sc.arena
        walls = Box(a.x_min_m, a.y_min_m, a.x_max_m, a.y_max_m) if a.walls else None
        self.arena = Arena(walls, [Box(b.x_min_m, b.y_min_m, b.x_max_m, b.y_max_m) for b in a.boxes])
        env = sc.environment
        self.truth = WorldTruth(
            self.body, self.arena, field_total_gauss=env.magnetic_field_gauss,
            field_inclination_deg=env.magnetic_inclination_deg,
            magnetic_azimuth_deg=env.magnetic_azimuth_deg,
            board_temperature_c=env.board_temperature_c, probe_temperature_c=env.probe_temperature_c)

        # -- power ----------------------------------------------------------------
        b = sc.battery
        battery = Battery(soc=b.initial_soc, cells=b.cells, packs=b.packs,
                          pack_capacity_ah=b.pack_capacity_ah,
                          pack_resistance_ohm=b.pack_resistance_ohm,
                          wiring_resistance_ohm=b.wiring_resistance_ohm)
        p = sc.power
        self.gpio = EmulatedGPIO()
        for sw in SWITCH_NAMES:
            self.gpio.set(sw, getattr(p, sw))
        self.power = Power(
            battery, UndervoltageCutoff(p.cutoff_off_v, p.cutoff_on_v, initial_v=battery.terminal_v),
            self.gpio, logic_base_current_a=p.logic_base_current_a,
            module_current_a={"sensor_power": p.sensor_module_current_a,
                              "motor_logic_power": p.motor_logic_current_a, "motor_power": 0.0},
            aux_current_a=p.aux_current_a)
        self.power.on_rail_change("motor_logic_power", self._motor_logic_changed)
        self.power.on_rail_change("motor_power", self._motor_line_changed)
        q = sc.as1540
        self.as1540 = AS1540(self.power.as1540_inputs_v, self.rng("as1540"), vref_v=q.vref_v,
                             dividers=q.dividers, noise_lsb=q.noise_lsb)
        self.i2c.attach(self.as1540.address, self.as1540)

        # -- firmware modules -------------------------------------------------------
        self.modules: dict[str, Any] = {}
        if attach_firmware:
            self._attach_firmware()
        self.power.start()

        self._dt_s = sc.physics.step_s
        self._physics_event = self.clock.schedule_every(
            self._dt_s, self._physics_step, priority=PRIORITY_PHYSICS)

        # -- fault injection ----------------------------------------------------------
        short = {"motor_controller": "motor", "sensor_module": "sensor"}
        sensor = self.modules.get("sensor_module")
        self.faults = Faults(
            self.clock, self.i2c, self.rng("faults"),
            modules={short.get(k, k): v for k, v in self.modules.items()},
            set_battery_voltage=self.power.set_battery_voltage,
            wheels=dict(zip(WHEEL_NAMES, self.wheels, strict=True)),
            chips=sensor_module_chips(sensor) if sensor is not None else None)
        for i, (kind, params) in enumerate(sc.faults):
            try:
                self.faults.apply(kind, params)
            except FaultError as e:
                raise ScenarioError(f"faults[{i}]", str(e), sc.source) from None

    # -- assembly ------------------------------------------------------------------
    def _attach_firmware(self) -> None:
        sc = self.scenario
        mc = MotorControllerFirmware(self.clock, self.wheels, self.power, sc.motor_controller,
                                     self.rng("firmware.motor_controller"))
        self.attach_module("motor_controller", mc, "motor_logic_power")
        sm = SensorModuleFirmware(self.clock, self.truth, sc.sensor_module,
                                  self.rng("firmware.sensor_module"),
                                  unit_rng=self.unit_rng("firmware.sensor_module"))
        self.attach_module("sensor_module", sm, "sensor_power")

    def attach_module(self, name: str, module: PoweredModule, rail: str) -> None:
        """Put ``module`` (power_on/power_off, ``.slave`` at ``.address``) on the host bus
        and on ``rail``; it boots at once if the rail is up."""
        if name in self.modules:
            raise ValueError(f"module {name!r} already attached")
        self.i2c.attach(module.address, module.slave)  # type: ignore[attr-defined]
        self.modules[name] = module
        self.power.attach(rail, module)

    def unit_rng(self, name: str) -> np.random.Generator | None:
        """The stream of the parts' manufacturing draws when the scenario names the unit
        (``unit_seed``); None: they come from the run's own streams (each seed another robot)."""
        unit = self.scenario.unit_seed
        if unit < 0:
            return None
        ss = np.random.SeedSequence(unit, spawn_key=(zlib.crc32(f"unit.{name}".encode()),))
        return np.random.Generator(np.random.PCG64(ss))

    def rng(self, name: str) -> np.random.Generator:
        """The random stream ``name``, derived from the seed and the name alone, so a new
        consumer never shifts the others."""
        ss = np.random.SeedSequence(self.seed, spawn_key=(zlib.crc32(name.encode()),))
        return np.random.Generator(np.random.PCG64(ss))

    def _motor_logic_changed(self, on: bool) -> None:
        if not on:
            self.drivetrain.release()

    def _motor_line_changed(self, on: bool) -> None:
        if not on:
            self.drivetrain.motor_power_lost()

    # -- running ---------------------------------------------------------------------
    def _physics_step(self) -> None:
        dt = self._dt_s
        power = self.power
        i_motor = self.drivetrain.update_drive(power.motor_line_v, dt)
        self.body.step(dt)
        power.step(i_motor, dt)

    def run_for(self, dt_s: float) -> None:
        self.clock.sleep(dt_s)

    def now(self) -> float:
        return self.clock.now()
