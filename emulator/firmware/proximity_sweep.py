"""The sensor module firmware's proximity sweep (hardware.md section 4, docs/sensors.md).

Twelve VCNL4020 share the address 0x13, each on one branch of a MAX4562
switch. The sweep reads one sensor at a time, closing only its branch, in a
burst COMMAND..LOW_THRESHOLD_H. A sweep starts by checking that 0x13 is
silent with every switch open (a stuck switch shows up there), and every
read is checked against the configuration the firmware wrote, including a
per-sensor tag in the (unused) interrupt threshold register, which no
wired-AND of two different sensors can reproduce. Each step is scheduled for
the moment the previous transfers are over on the wire, so the achieved
sweep rate is the one the internal bus clock allows.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Final

from emulator.bus import I2CMessage
from emulator.chips import max4562 as mux
from emulator.chips import vcnl4020 as vcnl
from emulator.chips.branch_bus import BranchBus
from emulator.chips.max4562 import MAX4562
from emulator.chips.vcnl4020 import VCNL4020, DeferredProx
from emulator.clock import Event, VirtualClock, round_half_even, seconds_to_ns
from emulator.firmware.sensor_bus import BusMaster
from emulator.sensors.params import SensorModuleParams
from protocol import N_PROXIMITY, Presence

N_SWITCHES: Final = N_PROXIMITY // mux.BRANCHES
MIN_STEP_NS: Final = 100_000  # a sweep step never re-runs at the same instant
VCNL_COMMAND: Final = 0x07    # self-timed, proximity and ALS periodic
_VCNL_READ_LEN: Final = 11     # COMMAND 0x80 .. LOW_THRESHOLD_H 0x8A
# plain ints: ``int & IntFlag`` runs enum's Python ``__and__`` (every step tests one)
# The sweep's messages never change: built once (the bus does not modify messages),
# not three or four dataclass constructions per sweep step
_OPEN_SWITCH = tuple(I2CMessage(mux.BASE_ADDRESS + k, False, bytes((mux.SWITCHSET,)), 1)
                     for k in range(N_SWITCHES))
_CLOSE_BRANCH = tuple(tuple(I2CMessage(mux.BASE_ADDRESS + k, False,
                                       bytes((mux.SWITCHSET | mux.branch_bits(b),)), 1)
                            for b in range(mux.BRANCHES)) for k in range(N_SWITCHES))
_VCNL_READ_MSGS = (I2CMessage(vcnl.ADDRESS, False, b"\x80", 1),
                   I2CMessage(vcnl.ADDRESS, True, b"", _VCNL_READ_LEN))


def prox_tag(index: int) -> int:
    """Per-sensor tag: low nibble i, high nibble ~i; the AND of two different tags is no tag."""
    return (index & 0x0F) | ((~index & 0x0F) << 4)


def led_code(params: SensorModuleParams) -> int:
    """The VCNL4020 IR LED current register value for the configured current (10 mA steps)."""
    return max(0, min(20, params.vcnl_led_ma // 10))


class BranchSwitches:
    """The four MAX4562 as the firmware drives them: at most one branch closed at a time."""

    def __init__(self, master: BusMaster, present: Callable[[], int]) -> None:
        self.master = master
        self.present = present  # GET_PRESENCE bits found at boot (0 while probing)
        self.closed: tuple[int, int] | None = None
        self.unknown = False  # a failed transfer left the switch states unknown

    def select_msgs(self, i: int) -> list[I2CMessage]:
        """SWITCHSET commands that close sensor ``i``'s branch and nothing else."""
        j, b = divmod(i, mux.BRANCHES)
        msgs = []
        if self.unknown:
            present = self.present()
            msgs = [_OPEN_SWITCH[k] for k in range(N_SWITCHES)
                    if k != j and present & Presence.of("MAX4562", k)]
            self.unknown = False
            self.closed = None
        closed = self.closed
        if closed is not None and closed[0] != j:
            msgs.append(_OPEN_SWITCH[closed[0]])
        if closed != (j, b):
            msgs.append(_CLOSE_BRANCH[j][b])
            self.closed = (j, b)
        return msgs

    def select(self, i: int) -> bool:
        """Close sensor ``i``'s branch and nothing else (one switch element pair at a time)."""
        msgs = self.select_msgs(i)
        if not msgs:
            return True
        if self.master.transfer(msgs) is None:
            self.unknown = True
            return False
        return True

    def deselect(self) -> None:
        if self.unknown:
            present = self.present()
            for k in range(N_SWITCHES):
                if present & Presence.of("MAX4562", k):
                    self.master.write(mux.BASE_ADDRESS + k, bytes((mux.SWITCHSET,)))
            self.unknown = False
            self.closed = None
            return
        if self.closed is not None:
            self.master.write(mux.BASE_ADDRESS + self.closed[0], bytes((mux.SWITCHSET,)))
            self.closed = None


class ProximitySweep:
    """The sweep's state machine: one sensor per step, results published per whole sweep."""

    def __init__(self, clock: VirtualClock, switches: BranchSwitches, params: SensorModuleParams,
                 after: Callable[[float, Callable[[], None]], Any], branches: BranchBus | None = None,
                 eager: bool = True) -> None:
        """``branches`` (the board's switched branches) and not ``eager``: the readings are
        demand-driven (``published_prox``), the same values, computed when asked for."""
        self.clock = clock
        self.branches = branches
        self.eager = eager
        self._wire_ns: dict[int, int] = {}  # by the number of SWITCHSET writes, at _wire_bit_ns
        self._wire_bit_ns = 0
        self.switches = switches
        self.master = switches.master
        self.params = params
        self._after = after  # the firmware's one-shot scheduler (cancelled at reset)
        self._led = led_code(params)
        self._rate_code = params.vcnl_prox_rate & 7  # what every read is checked against
        self._present = 0  # the presence bits, read at the start of each sweep
        self._fitted = [False] * N_PROXIMITY  # per sensor: found at boot (from _present)
        # published: the latest complete sweep
        self.valid = 0
        self.prox_counts = [0] * N_PROXIMITY
        self.als_counts = [0] * N_PROXIMITY
        self.sweeps = 0
        self.last_sweep_s = 0.0
        self.corrupt_reads = 0
        self.stuck_detected = 0
        # the sweep in progress
        self._pos = 0
        self._valid = 0
        self._prox = [0] * N_PROXIMITY
        self._als = [0] * N_PROXIMITY
        # demand-driven: the measurement a sensor's reading stands for (None: _prox is it)
        self._prox_def: list[DeferredProx | None] = [None] * N_PROXIMITY
        self._pub_def: list[DeferredProx | None] = [None] * N_PROXIMITY
        self._corrupt = False
        self._started_ns = 0
        # the step event, queued again for each step (one Event per sweep, not per step);
        # None until the first step is scheduled through the firmware's ``after``
        self._event: Event | None = None
        self._stopped = False
        # the switches as the bus has them, resolved again after an attach/detach
        self._switch_devs: list[MAX4562 | None] = []
        self._sensor_devs: list[VCNL4020 | None] = []  # each sensor if alone on its branch
        self._switch_gen = -1
        self._branch_gen = -1

    def stop(self) -> None:
        """No more steps (the firmware halted: its tasks are cancelled, this one too)."""
        self._stopped = True
        if self._event is not None:
            self._event.cancel()

    def rate_hz(self) -> float:
        return 1.0 / self.last_sweep_s if self.last_sweep_s > 0 else 0.0

    def schedule(self, pause_s: float = 0.0) -> None:
        if self._stopped:
            return
        clock = self.clock
        now = clock.now_ns()
        delay = max(self.master.free_ns - now, MIN_STEP_NS) + round_half_even(pause_s * 1e9)
        ev = self._event
        if ev is None:
            self._event = self._after(delay / 1e9, self._step)
        else:
            # the instant and queue order ``after`` gives (schedule_in of delay / 1e9 s)
            clock.requeue_at_ns(ev, now + seconds_to_ns(delay / 1e9))

    def _step(self) -> None:
        master = self.master
        i = self._pos
        if i == 0:
            # found at boot, before the first sweep: once per sweep, not a call per step
            present = self.switches.present()
            if present != self._present:
                self._present = present
                self._fitted = [bool(present & Presence.of("VCNL4020", k))
                                for k in range(N_PROXIMITY)]
            self._started_ns = max(self.clock.now_ns(), master.free_ns)
            self._valid = 0
            self._corrupt = False
            # with every switch open nobody may answer at 0x13
            self.switches.deselect()
            if master.probe(vcnl.ADDRESS, count_error=False):
                self._corrupt = True
                self.stuck_detected += 1
                master.errors += 1
        if self._fitted[i] and (self.eager or not self._read_deferred(i)):
            self._read(i)
        i += 1
        if i < N_PROXIMITY:
            self._pos = i
            self.schedule()
            return
        self.switches.deselect()
        self._pos = 0
        valid = 0 if self._corrupt else self._valid
        self.valid = valid
        self.prox_counts = [c if valid >> n & 1 else 0 for n, c in enumerate(self._prox)]
        self.als_counts = [c if valid >> n & 1 else 0 for n, c in enumerate(self._als)]
        self._pub_def = [m if valid >> n & 1 else None for n, m in enumerate(self._prox_def)]
        self.sweeps += 1
        self.last_sweep_s = (master.free_ns - self._started_ns) / 1e9
        # paced sweeps: the next one starts a period after this one started (at once if late)
        next_ns = self._started_ns + round_half_even(self.params.sweep_period_s * 1e9)
        wait_s = max(0, next_ns - master.free_ns) / 1e9
        self.schedule(self.params.sweep_pause_s + wait_s)

    def published_prox(self) -> list[int]:
        """PROXIMITY counts of the latest complete sweep (GET_PROXIMITY)."""
        return [c if m is None else m.counts() for c, m in zip(self.prox_counts, self._pub_def, strict=True)]

    def _read(self, i: int) -> None:
        # switch commands and the sensor's burst read, queued as one transaction
        msgs = self.switches.select_msgs(i)
        msgs += _VCNL_READ_MSGS
        res = self.master.transfer(msgs)
        if res is None:
            self.switches.unknown = True  # the next step rewrites every switch
            return
        self._check(i, res[-1], None)

    def _read_deferred(self, i: int) -> bool:
        """``_read`` with the measurement left in the chip (computed when GET_PROXIMITY asks).

        The switches and the sensor see the same accesses at the same instant and the
        bus the same wire time. Applies when the transaction cannot go otherwise: no
        tap on the bus, every switch attached, acknowledging, not stuck and in the state
        the firmware believes, and sensor ``i`` alone on its branch, acknowledging;
        False otherwise, nothing done.
        """
        branches = self.branches
        master = self.master
        bus = master.bus
        switches = self.switches
        if branches is None or bus.taps or switches.unknown:
            return False
        devs = self._switch_devs
        if self._switch_gen != bus.generation or self._branch_gen != branches.generation:
            # who is where changes only at an attach/detach or a device added to a branch
            devs = []
            for k in range(N_SWITCHES):
                sw = branches.switches.get(k)
                devs.append(sw if sw is not None and bus.device(mux.BASE_ADDRESS + k) is sw else None)
            self._switch_devs = devs
            sensors: list[VCNL4020 | None] = []
            for n in range(N_PROXIMITY):
                dev = branches.sole_device(n // mux.BRANCHES, n % mux.BRANCHES, vcnl.ADDRESS)
                sensors.append(dev if isinstance(dev, VCNL4020) else None)
            self._sensor_devs = sensors
            self._switch_gen = bus.generation
            self._branch_gen = branches.generation
        closed = switches.closed
        closed_j = -1 if closed is None else closed[0]
        for k in range(N_SWITCHES):
            sw = devs[k]
            if sw is None or not sw.powered or sw.stuck_closed:
                return False
            expect = mux.branch_bits(closed[1]) if closed is not None and closed_j == k else 0
            if sw.switches != expect:
                return False
        chip = self._sensor_devs[i]
        if chip is None or not chip.powered or not chip.can_defer:
            return False
        now = self.clock.now_ns()
        msgs = switches.select_msgs(i)
        for m in msgs:  # SWITCHSET writes, each with its STOP
            dev = bus.device(m.addr)
            if isinstance(dev, MAX4562):
                dev.i2c_address(False)
                dev.i2c_write(m.data)
                dev.i2c_stop()
        d = chip.read_deferred(_VCNL_READ_MSGS[0].data[0], _VCNL_READ_LEN)
        # the wire time depends on the number of SWITCHSET writes and the bit rate only
        if self._wire_bit_ns != bus.bit_time_ns:
            self._wire_ns.clear()
            self._wire_bit_ns = bus.bit_time_ns
        n_switch = len(msgs)
        wire = self._wire_ns.get(n_switch, -1)
        if wire < 0:
            msgs += _VCNL_READ_MSGS
            wire = bus.transaction_time_ns(msgs)
            self._wire_ns[n_switch] = wire
        bus.account_transaction(wire)
        master.free_ns = max(master.free_ns, now) + wire
        self._check(i, d, chip)
        return True

    def _check(self, i: int, d: bytes, chip: VCNL4020 | None) -> None:
        """Sensor ``i``'s burst read ``d``, checked against the configuration; ``chip``: the
        read was deferred (its PROX_RESULT bytes may stand for a pending measurement)."""
        if (d[0] & 0x9F != 0x80 | VCNL_COMMAND or d[1] != vcnl.PRODUCT_ID
                or d[2] != self._rate_code or d[3] & 0x3F != self._led
                or d[9] != 0x00 or d[10] != prox_tag(i)):
            # wired-AND garbage or a chip that lost its configuration
            self.corrupt_reads += 1
            self.master.errors += 1
            return
        self._als[i] = (d[5] << 8) | d[6]
        pending = chip.pending_prox() if chip is not None else None
        if pending is None:
            self._prox[i] = (d[7] << 8) | d[8]
        self._prox_def[i] = pending
        self._valid |= 1 << i
