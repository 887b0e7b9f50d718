"""The module drivers' rules, written once and free of I/O (the sync and async drivers run them).

Each rule is a *plan*: a generator that yields what it needs -

- ``(CALL, (name, fields))``: one command over the link; its result is the command's
  named answer (``protocol.answers``), or the link's error thrown in;
- ``(NOW, None)``: the host time in seconds (the driver's clock, or the event loop's) -

and returns the rule's value. ``host.drivers`` runs a plan blocking (``ModuleDriver._run``),
``host.aio`` awaiting (``AsyncModuleDriver._run``); neither decides anything.

Reboots (protocol-v1.md section 4): a module that reboots loses its configuration (gains,
watchdog, IMU config). The rules notice one when GET_STATUS shows ``uptime_ms`` behind
what the module must have reached by now - the last uptime seen plus the host time since,
less a tolerance (allowing for the 2^32 wrap, ``host.uptime``) - or a different
``reset_cause``. Comparing with the expected uptime, not only the last one seen, catches
every reboot, also a second one whose uptime has already passed the previous reading.
They check after any NACK or RESET (with the next answer), when GET_ENCODERS' timestamp
goes back and when GET_IMU's sample counter restarts (``host.drivers.imu_seq``). On a
reboot they bump ``epoch`` (so odometry knows old counts are void), run ``initialise()``
again and then the ``on_reboot`` hooks. GET_ENCODERS readings pass the plausibility
rules (``host.plausibility``).
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Mapping
from typing import Any, ClassVar, Final, TypeVar

from host.drivers.imu_seq import SeqWatch
from host.drivers.values import Identity, ImuConfig, ModuleStatus, PidGains, gain_to_q88
from host.errors import NoAcknowledge, RetriesExhausted, WrongModule
from host.plausibility import IMPLAUSIBLE_RETRIES, PLAUSIBLE, WENT_BACK, EncoderCheck, EncoderSample
from host.robot_constants import DEFAULT_IMU_CONFIG
from host.uptime import uptime_floor_ms, uptime_went_back
from protocol import DEFAULT_WATCHDOG_MS, ModuleId
from protocol.answers import fields_of

CALL: Final = 0  # arg: (command name, request fields); result: the named answer
NOW: Final = 1  # arg: None; result: the host time in seconds

T = TypeVar("T")
Plan = Generator[tuple[int, Any], Any, T]

_NONE: Final[dict[str, Any]] = {}


class ModuleRules:
    """The rules both modules follow: identity, status and reboot detection."""

    EXPECTED_MODULE_ID: ClassVar[int] = 0

    def __init__(self, address: int, note_rejected: Callable[[str, dict[str, Any]], None]) -> None:
        """``note_rejected``: the link's, told of an answer a rule refused."""
        self.address = address
        self.note_rejected = note_rejected
        self.epoch = 0
        self.reboots = 0
        self.implausible = 0  # readings that passed the link but no robot could produce: read again
        self.on_reboot: list[Callable[[ModuleRules], None]] = []
        """Called after a reboot was recovered (the module configured again)."""
        self.watchers: list[Callable[[], None]] = []
        """Told (no argument) as soon as ``reboots`` grows, before the recovery
        (``host.link.watch``: a recording's link events)."""
        self._last_status: ModuleStatus | None = None
        self._last_uptime_ms: int | None = None
        self._last_uptime_t = 0.0
        self._suspect = False

    def quiet(self) -> bool:
        """No reboot check is due: the ``call`` plan would only make the call (a driver may
        then make it without the plan, telling ``nacked`` of a NACK)."""
        return not self._suspect

    def nacked(self) -> None:
        """The module did not acknowledge: it may be rebooting."""
        self._suspect = True

    def call(self, name: str, fields: dict[str, Any]) -> Plan[Any]:
        """One command; after a NACK or a RESET the module may have rebooted: the next answer
        other than GET_STATUS's (the check itself) has it checked."""
        try:
            answer = yield CALL, (name, fields)
        except NoAcknowledge:
            self.nacked()
            raise
        if self._suspect and name != "GET_STATUS":
            self._suspect = False
            yield from self.check_reboot()
        return answer

    def call_fields(self, name: str, fields: dict[str, Any]) -> Plan[dict[str, Any]]:
        """``call`` with the answer's fields by name (arrays as lists)."""
        return fields_of((yield from self.call(name, fields)))

    def identify(self) -> Plan[Identity]:
        answer = yield from self.call("IDENTIFY", _NONE)
        return Identity(**answer._asdict())

    def status(self) -> Plan[ModuleStatus]:
        answer = yield from self.call("GET_STATUS", _NONE)
        st = ModuleStatus(**answer._asdict())
        now_s = yield NOW, None
        floor = uptime_floor_ms(self._last_uptime_ms, self._last_uptime_t, now_s)
        last = self._last_status
        rebooted = last is not None and (
            st.reset_cause != last.reset_cause
            or (floor is not None and uptime_went_back(st.uptime_ms, floor))
        )
        self._last_status = st
        self._last_uptime_ms, self._last_uptime_t = st.uptime_ms, now_s
        self._suspect = False
        if rebooted:
            self.epoch += 1
            self.reboots += 1
            for fn in self.watchers:
                fn()
            yield from self.initialise()
            for hook in list(self.on_reboot):
                hook(self)
        return st

    def check_reboot(self) -> Plan[bool]:
        """Ask GET_STATUS; whether it showed a reboot (recovered by then)."""
        before = self.reboots
        yield from self.status()
        return self.reboots != before

    def observe_uptime(self, uptime_ms: int) -> Plan[None]:
        """A timestamp the module returned; one going backwards triggers a status check."""
        now_s = yield NOW, None
        if self.uptime_went_back(uptime_ms, now_s):
            yield from self.check_reboot()

    def uptime_went_back(self, uptime_ms: int, now_s: float) -> bool:
        """Whether ``uptime_ms``, read at ``now_s``, is behind what the module must have reached
        (then its status must be checked); if not, it is the uptime remembered."""
        floor = uptime_floor_ms(self._last_uptime_ms, self._last_uptime_t, now_s)
        if floor is not None and uptime_went_back(uptime_ms, floor):
            return True
        self._last_uptime_ms, self._last_uptime_t = uptime_ms, now_s
        return False

    def reset(self) -> Plan[None]:
        """RESET: the module reboots after this answer; the next status() sees it."""
        yield from self.call("RESET", _NONE)
        self._suspect = True

    def start(self) -> Plan[Identity]:
        """Identify, take the status baseline and configure the module."""
        ident = yield from self.identify()
        if self.EXPECTED_MODULE_ID and ident.module != self.EXPECTED_MODULE_ID:
            raise WrongModule(self.address, ident.module_name, self.EXPECTED_MODULE_ID)
        yield from self.status()
        yield from self.initialise()
        return ident

    def initialise(self) -> Plan[None]:
        """Put the module's configuration in place (after start and after every reboot)."""
        return
        yield  # a plan that asks nothing


class MotorRules(ModuleRules):
    """The motor controller's: its configuration, and GET_ENCODERS' plausibility."""

    EXPECTED_MODULE_ID: ClassVar[int] = ModuleId.MOTOR

    def __init__(self, address: int, note_rejected: Callable[[str, dict[str, Any]], None],
                 watchdog_ms: int = DEFAULT_WATCHDOG_MS, gains: Mapping[int, PidGains] | None = None
                 ) -> None:
        super().__init__(address, note_rejected)
        self.encoder_check = EncoderCheck()
        # DEFAULT_WATCHDOG_MS is the spec's boot default; it is set explicitly so a reboot
        # cannot change it
        self.watchdog_ms = watchdog_ms
        self.gains = dict(gains or {})  # wheel (0..3, 0xFF all) -> gains; empty = firmware defaults

    def initialise(self) -> Plan[None]:
        yield from self.call("SET_WATCHDOG", {"timeout_ms": self.watchdog_ms})
        for wheel, g in self.gains.items():
            yield from self.set_pid(wheel, g)

    def set_pid(self, wheel: int, gains: PidGains) -> Plan[None]:
        yield from self.call("SET_PID", {"wheel": wheel, "kp": gain_to_q88(gains.kp),
                                         "ki": gain_to_q88(gains.ki), "kd": gain_to_q88(gains.kd)})

    def encoder_reading(self, r: Any, request_s: float, answer_s: float) -> tuple[EncoderSample, int]:
        """GET_ENCODERS' answer ``r`` asked at ``request_s`` and answered by ``answer_s``, and
        its plausibility verdict (``EncoderCheck.judge``: once per reading)."""
        s = EncoderSample(self.epoch, r.timestamp_ms, r.counts, request_s, answer_s)
        return s, self.encoder_check.judge(s)

    def encoders_taken(self, s: EncoderSample) -> tuple[int, tuple[int, int, int, int]]:
        """The reading the plan returns: the reference of the next (in the epoch after any
        reboot check)."""
        self.encoder_check.accept(s.with_epoch(self.epoch))
        c = s.counts
        return s.timestamp_ms, (c[0], c[1], c[2], c[3])

    def encoders(self, first: tuple[Any, EncoderSample, int] | None = None
                 ) -> Plan[tuple[int, tuple[int, int, int, int]]]:
        """Latch time and counts; a reading no wheel could produce (``host.plausibility``) is
        read again, up to ``IMPLAUSIBLE_RETRIES`` times, then ``RetriesExhausted``.
        ``first``: the first reading, made and judged already (answer, sample, verdict)."""
        for _ in range(IMPLAUSIBLE_RETRIES + 1):
            if first is None:
                t0 = yield NOW, None
                r = yield from self.call("GET_ENCODERS", _NONE)
                t1 = yield NOW, None
                s, verdict = self.encoder_reading(r, t0, t1)
            else:
                (r, s, verdict), first = first, None
            if verdict == WENT_BACK:  # a reboot restarts timestamp and counts; else it was hit
                rebooted = yield from self.check_reboot()
                verdict = PLAUSIBLE if rebooted else verdict
            if verdict == PLAUSIBLE:
                break
            self.implausible += 1  # a corruption the frame check missed: ask again
            self.note_rejected("GET_ENCODERS", fields_of(r))
        else:
            raise RetriesExhausted(self.address, "GET_ENCODERS",
                                   f"{IMPLAUSIBLE_RETRIES + 1} readings no wheel could produce")
        yield from self.observe_uptime(s.timestamp_ms)
        return self.encoders_taken(s)


class SensorModuleRules(ModuleRules):
    """The sensor module's: its IMU configuration, and GET_IMU's sample counter."""

    EXPECTED_MODULE_ID: ClassVar[int] = ModuleId.SENSOR

    def __init__(self, address: int, note_rejected: Callable[[str, dict[str, Any]], None],
                 imu_config: Mapping[str, int] | None = None) -> None:
        super().__init__(address, note_rejected)
        self.imu_config = ImuConfig(**(imu_config or DEFAULT_IMU_CONFIG))
        self.seq_watch = SeqWatch()

    def initialise(self) -> Plan[None]:
        yield from self.set_imu_config(self.imu_config)
        self.seq_watch.clear()

    def set_imu_config(self, cfg: ImuConfig) -> Plan[None]:
        yield from self.call("SET_IMU_CONFIG", {"accel_fs_g": cfg.accel_fs_g,
                                                "gyro_fs_dps": cfg.gyro_fs_dps, "odr_hz": cfg.odr_hz})
        self.imu_config = cfg

    def imu_sample(self, unit: int) -> Plan[tuple[int, tuple[int, int, int], tuple[int, int, int]]]:
        """(seq, accel, gyro) of IMU ``unit``; a counter that restarted has the status checked."""
        r = yield from self.call("GET_IMU", {"unit": unit})
        now_s = yield NOW, None
        if self.imu_restarted(unit, r.seq, now_s):
            yield from self.check_reboot()
        return r.seq, r.accel, r.gyro

    def imu_restarted(self, unit: int, seq: int, now_s: float) -> bool:
        """Record GET_IMU's ``seq`` of ``unit`` read at ``now_s``; True: the counter restarted,
        the status must be checked (``host.drivers.imu_seq``)."""
        return self.seq_watch.restarted(unit, seq, now_s, self.imu_config.odr_hz)
