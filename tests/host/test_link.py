"""Link layer and module drivers against the emulator's motor-controller firmware model.

Faults are forced through the bus taps (emulator.faults). The firmware's own
``rx_frames`` counter (accepted requests since boot) shows whether a command
reached the module once, so "re-read, never re-send" is checked from the
module's side.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import protocol

fw_mod = pytest.importorskip("emulator.firmware.motor_controller", reason="motor firmware model not built")
faults_mod = pytest.importorskip("emulator.faults", reason="emulator fault injection not built")

from emulator.bus import I2CBus  # noqa: E402
from emulator.clock import NS_PER_S, VirtualClock  # noqa: E402
from emulator.interfaces import BridgeMode, MotorSupply, WheelIO  # noqa: E402
from emulator.smbus import SMBus  # noqa: E402
from host.drivers import MotorController, PidGains  # noqa: E402
from host.link import ModuleError, NoAcknowledge, ProtocolClient, RetriesExhausted  # noqa: E402

ADDR = 0x10


class _Wheel(WheelIO):
    """Encoder turning at a fixed rate while the bridge drives; ADC at zero current."""

    def __init__(self, clock: VirtualClock) -> None:
        self.clock = clock
        self._pos = 0.0
        self._t = 0
        self._rate = 0.0

    def set_bridge(self, mode: BridgeMode, duty_permille: int) -> None:
        self._advance()
        self._rate = 0.0 if mode in (BridgeMode.OFF, BridgeMode.BRAKE) else 1000.0

    @property
    def alert(self) -> bool:
        return False

    def clear_alert(self) -> bool:
        return True

    def read_current_adc(self) -> int:
        return 2048

    def _advance(self) -> None:
        now = self.clock.now_ns()
        self._pos += self._rate * (now - self._t) / NS_PER_S
        self._t = now

    def encoder_count(self) -> int:
        self._advance()
        return math.floor(self._pos)


class _Supply(MotorSupply):
    def motor_supply_v(self) -> float:
        return 12.0


class Rig:
    def __init__(self, bitrate_hz: int = 100_000) -> None:
        self.clock = VirtualClock()
        self.i2c = I2CBus(self.clock, bitrate_hz)
        self.fw = fw_mod.MotorControllerFirmware(self.clock, [_Wheel(self.clock) for _ in range(4)], _Supply())
        self.i2c.attach(ADDR, self.fw.slave)
        self.fw.power_on()
        self.clock.sleep(0.06)
        self.bus = SMBus(self.i2c)
        self.faults = faults_mod.Faults(self.clock, self.i2c, np.random.default_rng(7), modules={"motor": self.fw})
        self.client = ProtocolClient(self.bus, ADDR, self.clock, version=1)
        self.motor = MotorController(self.client, watchdog_ms=1500, gains={0xFF: PidGains(3.0, 1.5, 0.0)})

    def rx_frames(self) -> int:
        return int(ProtocolClient(self.bus, ADDR, self.clock, version=1).call("GET_STATUS")["rx_frames"])


@pytest.fixture
def rig() -> Rig:
    return Rig()


def test_plain_exchange_and_identity(rig: Rig) -> None:
    ident = rig.motor.start()
    assert (ident.module_name, ident.protocol) == ("motor controller", 1)
    assert rig.motor.get_pid(2) == PidGains(3.0, 1.5, 0.0)
    assert rig.client.stats.rereads == rig.client.stats.busy_retries == 0


@pytest.mark.parametrize("rate", [0.3, 0.6])
def test_corrupted_responses_are_reread_not_resent(rig: Rig, rate: float) -> None:
    rig.motor.start()
    before = rig.rx_frames()
    rig.faults.corrupt(ADDR, direction="response", rate=rate, bits=1)
    client = ProtocolClient(rig.bus, ADDR, rig.clock, version=1, max_rereads=20)
    n = 40
    for i in range(n):
        client.call("SET_PID", wheel=i % 4, kp=256 + i, ki=0, kd=0)
        # a single flipped bit always changes the popcount: every answer we accept is genuine
        assert client.call("GET_PID", wheel=i % 4) == {"kp": 256 + i, "ki": 0, "kd": 0}
    assert client.stats.rereads > 0
    assert client.stats.resends == 0
    rig.faults.bus.taps.clear()
    # exactly one accepted request per call (+1 for rx_frames' own GET_STATUS)
    assert rig.rx_frames() - before == 2 * n + 1


@pytest.mark.parametrize("rate", [0.0, 0.6])
def test_call_values_are_the_answer_call_gives(rig: Rig, rate: float) -> None:
    """The dict-free call (every tick's reads) answers what ``call`` does, also when the
    first read was corrupted and the rules re-read it."""
    rig.motor.start()
    rig.faults.corrupt(ADDR, direction="response", rate=rate, bits=1)
    client = ProtocolClient(rig.bus, ADDR, rig.clock, version=1, max_rereads=20)
    layout = protocol.command("GET_PID").response_layout
    for i in range(12):
        client.call("SET_PID", wheel=i % 4, kp=256 + i, ki=i, kd=0)
        assert client.call_values("GET_PID", {"wheel": i % 4}) == (256 + i, i, 0)
        assert layout.from_values(client.call_values("GET_PID", {"wheel": i % 4})) == client.call(
            "GET_PID", wheel=i % 4)
    assert (client.stats.rereads > 0) == (rate > 0)


def test_the_link_follows_a_replaced_bus(rig: Rig) -> None:
    rig.motor.start()
    client = ProtocolClient(SMBus(I2CBus(rig.clock)), ADDR, rig.clock, version=1)  # nobody there
    with pytest.raises(NoAcknowledge):
        client.call("GET_STATUS")
    client.bus = rig.bus
    assert client.call("GET_STATUS")["uptime_ms"] > 0


def test_corrupted_requests_are_resent(rig: Rig) -> None:
    rig.motor.start()
    rig.faults.corrupt(ADDR, direction="request", rate=0.3, bits=1)
    client = ProtocolClient(rig.bus, ADDR, rig.clock, version=1, max_resends=20)
    for i in range(30):
        client.call("SET_WATCHDOG", timeout_ms=1000 + i)
    assert client.stats.resends > 0
    assert rig.fw.watchdog_ms == 1029
    # the resends recovered every rejected request: no error reached the caller
    assert (client.stats.module_errors, client.stats.exhausted) == (0, 0)
    assert not client.stats.errors_by_code


def test_resends_used_up_raise_retries_exhausted(rig: Rig) -> None:
    rig.motor.start()
    rig.faults.corrupt(ADDR, direction="request", rate=1.0, bits=1)
    client = ProtocolClient(rig.bus, ADDR, rig.clock, version=1, max_resends=2)
    with pytest.raises(RetriesExhausted, match="rejected as corrupted .* 3 times"):
        client.call("SET_WATCHDOG", timeout_ms=900)
    s = client.stats
    assert (s.resends, s.exhausted, s.module_errors, s.ok) == (2, 1, 0, 0)


def test_always_corrupted_response_exhausts_rereads(rig: Rig) -> None:
    rig.faults.corrupt(ADDR, direction="response", rate=1.0, bits=1)
    client = ProtocolClient(rig.bus, ADDR, rig.clock, version=1, max_rereads=3)
    with pytest.raises(RetriesExhausted, match="4 corrupted responses"):
        client.call("GET_STATUS")
    # 3 re-reads of the answer, then 3 of each of the two v1 IDENTIFYs the version discovery
    # tries before giving up
    assert (client.stats.rereads, client.stats.rediscoveries, client.stats.exhausted) == (9, 1, 1)


@pytest.mark.parametrize("factor", [5.0, 30.0])
def test_busy_is_retried(rig: Rig, factor: float) -> None:
    rig.faults.slow_module("motor", factor=factor, at_s=rig.clock.now())
    rig.clock.sleep(0.001)
    client = ProtocolClient(rig.bus, ADDR, rig.clock, version=1, max_busy_retries=100)
    assert client.call("IDENTIFY")["module"] == ord("M")
    assert client.stats.busy_retries > 0


def test_busy_forever_exhausts(rig: Rig) -> None:
    rig.faults.slow_module("motor", factor=1e5, at_s=rig.clock.now())
    rig.clock.sleep(0.001)
    client = ProtocolClient(rig.bus, ADDR, rig.clock, version=1, max_busy_retries=5)
    with pytest.raises(RetriesExhausted, match="BUSY"):
        client.call("IDENTIFY")
    assert client.stats.busy_retries == 5


@pytest.mark.parametrize(("address", "fault"), [(0x12, False), (ADDR, True)])
def test_nack_is_a_typed_error(rig: Rig, address: int, fault: bool) -> None:
    if fault:
        rig.faults.nack(ADDR, start_s=rig.clock.now())
    client = ProtocolClient(rig.bus, address, rig.clock, version=1)
    with pytest.raises(NoAcknowledge, match=f"0x{address:02X}"):
        client.call("IDENTIFY")
    assert client.stats.nacks == 1


def test_error_response_carries_its_code(rig: Rig) -> None:
    client = ProtocolClient(rig.bus, ADDR, rig.clock, version=1)
    with pytest.raises(ModuleError) as err:
        client.call("GET_IMU", unit=0)  # a sensor-module command
    assert err.value.code == protocol.ErrorCode.UNKNOWN_COMMAND
    assert client.stats.errors_by_code["UNKNOWN_COMMAND"] == 1
    assert (client.stats.module_errors, client.stats.exhausted) == (1, 0)


def test_reset_mid_run_is_detected_and_reinitialised(rig: Rig) -> None:
    rig.motor.start()
    seen: list[int] = []
    rig.motor.on_reboot.append(lambda m: seen.append(m.epoch))
    rig.faults.reset_module("motor", at_s=rig.clock.now() + 0.2)
    nacks = 0
    for _ in range(60):  # a 100 Hz loop for 0.6 s
        try:
            rig.motor.set_speed([100, 100, 100, 100])
            rig.motor.read_encoders()
        except NoAcknowledge:
            nacks += 1
        rig.clock.sleep(0.01)
    assert nacks > 0
    assert (rig.motor.reboots, seen) == (1, [1])
    # configuration is back: our gains and watchdog, not the firmware's defaults
    assert rig.motor.get_pid(1) == PidGains(3.0, 1.5, 0.0)
    assert rig.fw.watchdog_ms == 1500
    assert rig.motor.read_encoders().epoch == 1


def test_reset_seen_from_timestamps_without_a_nack(rig: Rig) -> None:
    rig.motor.start()
    rig.clock.sleep(1.0)
    rig.motor.read_encoders()
    rig.faults.reset_module("motor", at_s=rig.clock.now() + 0.01)
    rig.clock.sleep(0.2)  # reboot happens while the host is not talking
    reading = rig.motor.read_encoders()
    assert rig.motor.reboots == 1
    assert reading.epoch == 1


def test_no_reboot_reported_on_a_quiet_bus(rig: Rig) -> None:
    rig.motor.start()
    for _ in range(20):
        rig.motor.read_encoders()
        rig.clock.sleep(0.05)
    assert not rig.motor.check_reboot()
    assert rig.motor.reboots == 0


def test_each_answer_is_the_modules_latest_one(rig: Rig) -> None:
    # the link reuses its i2c_msg buffers: every call must still return what the module
    # answered that time, for the same and for different commands, after an error too
    rig.motor.start()
    rig.motor.set_speed([100, 100, 100, 100])
    counts = []
    for _ in range(5):
        rig.clock.sleep(0.05)
        counts.append(rig.motor.encoders()[1][0])
        assert rig.motor.get_pid(1) == PidGains(3.0, 1.5, 0.0)  # another size of answer between
    assert counts == sorted(counts) and len(set(counts)) == 5
    with pytest.raises(ModuleError):
        rig.client.call("GET_IMU", unit=0)  # not a motor command: an error frame in the buffer
    assert rig.motor.encoders()[1][0] > counts[-1]


def test_the_links_names_are_imported_from_host_link_where_they_were() -> None:
    # the rules (host.link_rules) and the blocking driver (host.link_client) have their own
    # modules; users' imports from host.link stay as they were
    import host.link as link
    import host.link_client
    import host.link_rules

    assert link.ProtocolClient is host.link_client.ProtocolClient
    assert issubclass(link.ProtocolClient, host.link_rules.LinkRules)
    for name in ("LinkRules", "LinkStats", "Bus", "WRITE", "READ", "SLEEP", "DONE",
                 "ERROR_RESPONSE_LEN", "Action", "Exchange", "Rules"):
        assert getattr(link, name) is getattr(host.link_rules, name), name
    for name in ("LinkError", "ModuleError", "NoAcknowledge", "RetriesExhausted",
                 "UnsupportedVersion", "MessageCache"):
        assert hasattr(link, name), name
