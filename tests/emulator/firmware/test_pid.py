"""The AVR221-style integer PID of the motor controller, against a first-order fake plant."""

from __future__ import annotations

import pytest

from emulator.firmware.pid import MAX_I_TERM, OUTPUT_MAX, Pid

T_US = 10_000  # 10 ms, the motor controller's period
Q = 256  # Q8.8 one


class FirstOrderPlant:
    """Speed responds to duty with gain ``k`` (mm/s per per-mille) and time constant ``tau``.

    Integrated exactly over one period (zero-order hold on the duty), plus an
    optional constant load that needs ``load`` per mille to hold any speed.
    """

    def __init__(self, k: float = 0.9, tau_s: float = 0.03, period_s: float = 0.01,
                 load: float = 0.0) -> None:
        import math

        self.k = k
        self.a = math.exp(-period_s / tau_s)
        self.load = load
        self.v = 0.0

    def step(self, duty: float) -> float:
        target = self.k * (duty - self.load)
        self.v = target + (self.v - target) * self.a
        return self.v


@pytest.mark.parametrize(
    ("kp", "error", "expected"),
    [
        (Q, 100, 100),  # kp = 1.0 per mille per mm/s
        (Q // 2, 100, 50),
        (3 * Q, -100, -300),
        (Q + 1, 255, 255),  # 255 * 257 / 256 = 255.996 truncates toward zero
        (Q + 1, -255, -255),  # and symmetrically for negative errors (C division)
        (10 * Q, 500, OUTPUT_MAX),  # output clamp
        (10 * Q, -500, -OUTPUT_MAX),
        (0, 500, 0),
    ],
)
def test_proportional_term_and_output_clamp(kp: int, error: int, expected: int) -> None:
    pid = Pid(kp, 0, 0, T_US)
    assert pid.step(error, 0) == expected


@pytest.mark.parametrize(("ki", "error", "steps", "expected"), [
    # ki = 100/256 per mille per mm; error 100 mm/s held for 10 steps of 10 ms
    # is 10 mm of integral: i term = 100/256 * 10 * ... in per mille
    (100 * Q, 100, 10, 1000),  # 100 per mille per mm x 10 mm = 1000
    (10 * Q, 100, 10, 100),
    (10 * Q, -100, 10, -100),
    (10 * Q, 50, 4, 20),  # 2 mm x 10
])
def test_integral_term_is_gain_times_time_integral(ki: int, error: int, steps: int,
                                                   expected: int) -> None:
    pid = Pid(0, ki, 0, T_US)
    out = 0
    for _ in range(steps):
        out = pid.step(error, 0)
    assert out == expected


def test_integral_is_independent_of_the_control_period() -> None:
    # The same error held for the same time gives the same integral term at 5 and 20 ms.
    fast, slow = Pid(0, 10 * Q, 0, 5_000), Pid(0, 10 * Q, 0, 20_000)
    out_fast = [fast.step(100, 0) for _ in range(20)][-1]
    out_slow = [slow.step(100, 0) for _ in range(5)][-1]
    assert out_fast == out_slow == 100


def test_derivative_acts_on_measurement_not_on_setpoint() -> None:
    pid = Pid(0, 0, Q, T_US)  # kd = 1 per mille per (mm/s per s)
    assert pid.step(0, 0) == 0
    # a setpoint step alone gives no derivative kick
    assert pid.step(500, 0) == 0
    # the measurement rising 1 mm/s in 10 ms is 100 mm/s^2: -100 per mille
    assert pid.step(500, 1) == -100
    assert pid.step(500, 1) == 0
    assert pid.step(500, 0) == 100


def test_first_step_after_reset_has_no_derivative_spike() -> None:
    pid = Pid(0, 0, 10 * Q, T_US)
    pid.step(0, 0)
    pid.reset()
    # after a reset the wheel may already be turning fast: no kick from a stale history
    assert pid.step(300, 300) == 0


def test_integral_clamp_bounds_the_wound_up_term() -> None:
    pid = Pid(0, 50 * Q, 0, T_US)
    for _ in range(10_000):  # saturated for 100 s against a blocked wheel
        pid.step(1000, 0)
    i_term = pid.integral * pid.ki * T_US / 1_000_000
    assert i_term <= MAX_I_TERM
    # once the error reverses, the output leaves saturation within a bounded time,
    # not after unwinding 100 s of accumulated error
    steps = 0
    while pid.step(0, 1000) > 0:
        steps += 1
    assert steps <= 3


def test_set_gains_reclamps_the_stored_sum() -> None:
    pid = Pid(0, Q, 0, T_US)
    for _ in range(5_000):
        pid.step(1000, 0)
    pid.set_gains(0, 100 * Q, 0)
    assert pid.integral * 100 * Q * T_US // 1_000_000 <= MAX_I_TERM


def test_reset_clears_the_integral() -> None:
    pid = Pid(0, 10 * Q, 0, T_US)
    for _ in range(10):
        pid.step(100, 0)
    pid.reset()
    assert pid.integral == 0
    assert pid.step(0, 0) == 0


@pytest.mark.parametrize(("kp", "ki", "kd", "period_us"), [
    (-1, 0, 0, T_US), (0, 0x10000, 0, T_US), (0, 0, -5, T_US), (0, 0, 0, 0),
])
def test_invalid_gains_or_period_are_refused(kp: int, ki: int, kd: int, period_us: int) -> None:
    with pytest.raises(ValueError):
        Pid(kp, ki, kd, period_us)


def test_sign_symmetry() -> None:
    a, b = Pid(700, 3000, 20, T_US), Pid(700, 3000, 20, T_US)
    for sp, m in [(200, 0), (200, 30), (200, 90), (200, 150), (200, 210), (200, 199)]:
        assert a.step(sp, m) == -b.step(-sp, -m)


def _run(pid: Pid, plant: FirstOrderPlant, setpoint: int, steps: int) -> list[float]:
    out = []
    measured = 0
    for _ in range(steps):
        duty = pid.step(setpoint, measured)
        v = plant.step(duty)
        measured = round(v)
        out.append(v)
    return out


def test_pi_removes_steady_state_error_that_p_alone_leaves() -> None:
    p_only = _run(Pid(2 * Q, 0, 0, T_US), FirstOrderPlant(load=30), 200, 200)
    pi = _run(Pid(2 * Q, 20 * Q, 0, T_US), FirstOrderPlant(load=30), 200, 200)
    assert abs(p_only[-1] - 200) > 20
    assert abs(pi[-1] - 200) < 1.0


def test_closed_loop_step_on_first_order_plant_is_well_damped() -> None:
    v = _run(Pid(2 * Q, 20 * Q, 0, T_US), FirstOrderPlant(load=30), 200, 100)
    assert max(v) < 200 * 1.15
    settled = next(i for i in range(len(v)) if all(abs(x - 200) <= 10 for x in v[i:]))
    assert settled * 10 < 300  # ms


def _run_second_order(pid: Pid, setpoint: int, steps: int) -> list[float]:
    # two 30 ms lags in series (motor electrical + mechanical, roughly): a plant
    # on which a PI loop overshoots and derivative action adds damping
    lag1, lag2 = FirstOrderPlant(k=0.9, tau_s=0.03), FirstOrderPlant(k=1.0, tau_s=0.03)
    out, measured = [], 0
    for _ in range(steps):
        v = lag2.step(lag1.step(pid.step(setpoint, measured)))
        measured = round(v)
        out.append(v)
    return out


def test_derivative_on_measurement_damps_the_loop() -> None:
    no_d = _run_second_order(Pid(4 * Q, 40 * Q, 0, T_US), 200, 150)
    with_d = _run_second_order(Pid(4 * Q, 40 * Q, 4, T_US), 200, 150)
    assert max(no_d) > 215
    assert max(with_d) < 210
