"""The assembled Emulator: public API, power cutoff on the bus, driving, determinism."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

from emulator import Emulator
from emulator.chips.as1540 import command_byte
from emulator.interfaces import BridgeMode

sys.path.insert(0, str(Path(__file__).parent / "power"))
from fake_module import FakeModule  # noqa: E402

BOOT_S = {"motor_logic_power": 0.050, "sensor_power": 0.200}  # protocol-v1.md section 7
FAKE_ADDR = {"motor_logic_power": 0x20, "sensor_power": 0x21}


def acks(emu: Emulator, addr: int) -> bool:
    try:
        emu.i2c.write(addr, b"")
    except OSError:
        return False
    return True


def pack_v_from_adc(emu: Emulator) -> float:
    code_bytes = emu.bus.read_i2c_block_data(0x48, command_byte(2), 2)
    return ((code_bytes[0] << 8) | code_bytes[1]) * 2.5 / 4096 * 6


def module_addresses(emu: Emulator) -> dict[str, list[tuple[int, float]]]:
    """Every module on each logic rail: the real firmware (if it exists yet) and a fake."""
    out: dict[str, list[tuple[int, float]]] = {r: [] for r in BOOT_S}
    real = {"motor_controller": "motor_logic_power", "sensor_module": "sensor_power"}
    for name, mod in emu.modules.items():
        if name in real:
            out[real[name]].append((mod.address, BOOT_S[real[name]]))
    for rail, addr in FAKE_ADDR.items():
        emu.attach_module(f"fake_{rail}", FakeModule(emu.clock, addr, BOOT_S[rail]), rail)
        out[rail].append((addr, BOOT_S[rail]))
    return out


def test_public_api() -> None:
    emu = Emulator(seed=0)
    assert emu.clock.now() == 0.0
    emu.run_for(0.25)
    assert emu.clock.now() == pytest.approx(0.25)
    emu.clock.sleep(0.25)
    assert emu.clock.now() == pytest.approx(0.5)
    assert emu.truth.pose == (0.0, 0.0, 0.0)
    assert len(emu.wheels) == 4
    assert all(emu.gpio.get(n) for n in ("sensor_power", "motor_logic_power", "motor_power"))
    assert hasattr(emu.bus, "i2c_rdwr") and hasattr(emu.bus, "read_i2c_block_data")
    assert 0x48 in emu.i2c.addresses


def test_scenario_from_file_and_dict(tmp_path: Path) -> None:
    path = tmp_path / "robot.toml"
    path.write_text("[robot]\nstart_x_m = 0.5\nstart_heading_deg = 90\n")
    a = Emulator(scenario=path, seed=1)
    b = Emulator(scenario={"robot": {"start_x_m": 0.5, "start_heading_deg": 90}}, seed=1)
    assert a.truth.pose == b.truth.pose == pytest.approx((0.5, 0.0, math.pi / 2))


def test_cutoff_falling_hysteresis_and_boot_times() -> None:
    emu = Emulator(seed=0)
    mods = module_addresses(emu)
    all_addrs = [a for lst in mods.values() for a, _ in lst]
    emu.run_for(0.3)
    assert all(acks(emu, a) for a in all_addrs)
    assert pack_v_from_adc(emu) == pytest.approx(emu.power.pack_v, rel=0.02)

    # a falling pack crosses 9.3 V
    # (the logic load sags the terminal ~30 mV below the open-circuit voltage)
    for v in (11.0, 10.0, 9.5, 9.4, 9.35):
        emu.power.set_battery_voltage(v)
        emu.run_for(0.01)
        assert all(acks(emu, a) for a in all_addrs)
    emu.power.set_battery_voltage(9.25)
    emu.run_for(0.01)
    assert not any(acks(emu, a) for a in all_addrs)
    assert acks(emu, 0x48)
    assert pack_v_from_adc(emu) == pytest.approx(9.25, rel=0.02)

    emu.power.set_battery_voltage(9.5)
    emu.run_for(0.5)
    assert not any(acks(emu, a) for a in all_addrs)
    assert pack_v_from_adc(emu) == pytest.approx(9.5, rel=0.02)

    emu.power.set_battery_voltage(9.6)
    t_on = emu.clock.now()
    for addr, boot_s in sorted((p for lst in mods.values() for p in lst), key=lambda p: p[1]):
        target_ns = round((t_on + boot_s - 0.002) * 1e9)
        emu.clock.advance_to_ns(max(target_ns, emu.clock.now_ns()))
        assert not acks(emu, addr), hex(addr)
    emu.clock.advance_to_ns(round((t_on + max(BOOT_S.values()) + 0.002) * 1e9))
    emu.run_for(0.01)
    assert all(acks(emu, a) for a in all_addrs)
    fakes = [emu.modules[f"fake_{r}"] for r in FAKE_ADDR]
    assert all(f.causes == [1, 2] for f in fakes)


def test_switch_on_reports_cause_1_and_boots() -> None:
    emu = Emulator(seed=0)
    module_addresses(emu)
    fake = emu.modules["fake_sensor_power"]
    emu.gpio.set("sensor_power", False)
    emu.run_for(0.01)
    assert not acks(emu, fake.address)
    emu.gpio.set("sensor_power", True)
    emu.run_for(0.25)
    assert acks(emu, fake.address)
    assert fake.causes == [1, 1]
    assert emu.modules["fake_motor_logic_power"].causes == [1]


def test_motor_load_sags_the_pack() -> None:
    emu = Emulator(seed=0, attach_firmware=False)
    emu.power.set_battery_voltage(12.0)
    emu.run_for(0.02)                      # the bridges' supply start-up
    for w in emu.wheels:
        w.set_bridge(BridgeMode.FORWARD, 1000)
    emu.run_for(0.002)
    assert emu.power.pack_v < 12.0 - 1.0   # ~18 A of starting current through ~0.07 ohm
    assert emu.power.cutoff.on
    emu.run_for(1.0)
    assert emu.power.pack_v > 11.5         # free running: ~1.5 A


@pytest.mark.parametrize(("ocv_v", "motors", "transitions"), [(9.32, False, 1), (10.6, True, 2)])
def test_loaded_pack_near_threshold_cuts_once_and_does_not_chatter(
    ocv_v: float, motors: bool, transitions: int
) -> None:
    # 9.32 V: the logic load alone sags the terminal below 9.3 V; after the cut the pack
    # recovers by ~30 mV, far inside the band, and stays off. 10.6 V: four starting
    # motors sag it below 9.3 V; the cut drops the load (the motor MCU loses power, its
    # bridge inputs fall to OFF), the pack recovers above 9.6 V and reconnects once.
    emu = Emulator(scenario={"battery": {"wiring_resistance_ohm": 0.1}}, seed=0)
    module_addresses(emu)
    emu.run_for(0.3)
    emu.power.set_battery_voltage(ocv_v)
    if motors:
        for w in emu.wheels:
            w.set_bridge(BridgeMode.FORWARD, 1000)
    emu.run_for(2.0)
    cut = emu.power.cutoff
    assert cut.transitions == transitions
    assert cut.on is (ocv_v >= 9.6)
    assert all(w.bridge.mode == BridgeMode.OFF for w in emu.wheels)
    assert acks(emu, 0x48)
    assert pack_v_from_adc(emu) == pytest.approx(emu.power.pack_v, rel=0.02)


def test_driving_straight_moves_the_truth_along_x() -> None:
    # equal wheels and symmetric motors: open loop, the motors' CW/CCW asymmetry alone
    # would curve the path (tests/emulator/plant/test_motor_asymmetry.py)
    emu = Emulator(scenario={"wheels": {"diameters_mm": [114, 114, 114, 114]},
                             "motor": {"k_cw_ccw": [0, 0, 0, 0], "friction_cw_ccw": [0, 0, 0, 0]}},
                   seed=0, attach_firmware=False)
    for w in emu.wheels:
        w.set_bridge(BridgeMode.FORWARD, 500)
    emu.run_for(1.0)
    x0 = emu.truth.pose[0]
    emu.run_for(1.0)
    x, y, h = emu.truth.pose
    v_wheel = sum(w.omega_rad_s * w.radius_m for w in emu.wheels) / 4
    assert x - x0 == pytest.approx(v_wheel * 1.0, rel=0.02)
    assert abs(y) < 1e-6 and abs(h) < 1e-6


def test_turning_in_place_turns_less_than_nominal_odometry() -> None:
    emu = Emulator(seed=0, attach_firmware=False)
    c0 = [w.encoder_count() for w in emu.wheels]
    for i, w in enumerate(emu.wheels):
        w.set_bridge(BridgeMode.REVERSE if i < 2 else BridgeMode.FORWARD, 600)
    emu.run_for(1.5)
    d = [(w.encoder_count() - c) / 5760 * math.pi * 0.114 for w, c in zip(emu.wheels, c0, strict=True)]
    odo = ((d[2] + d[3]) - (d[0] + d[1])) / 2 / 0.255
    true = emu.truth.pose[2]
    assert 0 < true < odo / 1.3


def test_motor_power_switch_stops_the_drive() -> None:
    emu = Emulator(seed=0, attach_firmware=False)
    for w in emu.wheels:
        w.set_bridge(BridgeMode.FORWARD, 800)
    emu.run_for(0.5)
    assert all(w.current_a > 0 for w in emu.wheels)
    emu.gpio.set("motor_power", False)
    emu.run_for(0.01)
    assert all(w.current_a == 0.0 for w in emu.wheels)
    assert emu.power.motor_supply_v() == 0.0


def _trace(seed: int) -> tuple[object, ...]:
    emu = Emulator(seed=seed, attach_firmware=False)
    for i, w in enumerate(emu.wheels):
        w.set_bridge(BridgeMode.FORWARD, 400 + 100 * i)
    emu.run_for(0.5)
    adc = tuple(w.read_current_adc() for w in emu.wheels for _ in range(5))
    pack = tuple(emu.bus.read_i2c_block_data(0x48, command_byte(2), 2) for _ in range(5))
    emu.run_for(0.5)
    return (emu.truth.pose, adc, pack, tuple(w.encoder_count() for w in emu.wheels))


def test_same_seed_same_trajectory_bit_for_bit() -> None:
    a, b = _trace(3), _trace(3)
    assert a == b
    assert repr(a[0]) == repr(b[0])


def test_different_seed_changes_the_noise() -> None:
    a, b = _trace(3), _trace(4)
    assert a[1] != b[1]


def test_named_streams_are_independent_of_consumers() -> None:
    e1, e2 = Emulator(seed=9), Emulator(seed=9)
    e2.rng("some.new.consumer").standard_normal(100)
    assert e1.rng("wheel.left_front").integers(1 << 30) == e2.rng("wheel.left_front").integers(1 << 30)


def _bus_trace(seed: int) -> list[bytes]:
    """Bytes on the host bus from every attached module and the AS1540, firmware included."""
    import protocol

    emu = Emulator(seed=seed)
    emu.run_for(0.3)
    out: list[bytes] = []
    for _ in range(3):
        for name, mod in sorted(emu.modules.items()):
            if name == "sensor_module":
                req = protocol.request("GET_IMU", unit=0)
                size = protocol.command("GET_IMU").response_frame_size
            else:
                req = protocol.request("GET_STATUS")
                size = protocol.command("GET_STATUS").response_frame_size
            emu.i2c.write(mod.address, req)
            emu.run_for(0.001)
            out.append(emu.i2c.read(mod.address, size))
        out.append(bytes(emu.bus.read_i2c_block_data(0x48, command_byte(2), 2)))
        emu.run_for(0.05)
    return out


def test_same_seed_same_bus_bytes_with_the_firmware_attached() -> None:
    assert _bus_trace(5) == _bus_trace(5)
