"""The rotation (5.5) and square (5.6, UMBmark) sections of docs/fidelity.md, for docs/gen_fidelity.py.

Jobs are module-level functions (a process pool runs them); each returns plain data.
"""

from __future__ import annotations

import importlib.resources
import math
import tomllib
from pathlib import Path
from typing import Any

from emulator.experiments.procedures import one_robot, square_lap
from emulator.experiments.rotation import rotate, rotate_run
from emulator.experiments.umbmark import UmbmarkRun, umbmark

# rotation: cycles n and wheel speeds, seeds 0 .. ROTATE_SEEDS - 1 each (each seed is
# another robot: the unit's draws vary, so the spread includes production)
ROTATE_NS = (1, 4, 10)
ROTATE_SPEEDS = (50.0, 100.0, 200.0)
ROTATE_SEEDS = 6
ROTATE_ANGLE = 90.0
# independent turns (4 x LEFT, seed 0): (correction, speed, stop)
TURNS = ((1.04, 50.0, "thesis"), (1.04, 100.0, "thesis"), (1.04, 200.0, "thesis"),
         (1.04, 50.0, "ramped"), (1.04, 200.0, "ramped"), (1.0, 50.0, "thesis"))
# the square: the thesis's repeated runs (5.6.2): SQUARE_N runs per direction (seeds
# 0 .. N - 1 CW, N .. 2N - 1 CCW), every source on and each source switched off alone on
# the same seeds, compared run for run; a lap costs about 10 s of CPU here (pure)
SQUARE_SIDE = 900.0
SQUARE_SPEED = 50.0
SQUARE_N = 10
UNIT_SEED = 0
ALL_ON = "all sources on"
# each error source switched off on its own (scenario keys), against "all on"
SOURCES: dict[str, dict[str, Any]] = {
    "all sources on": {},
    "gyro z scale error, the type's mean (-3.4 %)": {
        "sensor_module": {"l3gd20": {"scale_error": [0.0, 0.0, 0.0]}}},
    "gyro scale factor of the unit (sigma 1 %)": {"sensor_module": {"l3gd20": {"scale_sigma": 0.0}}},
    "gyro white noise and bias wander (incl. the calibration residual)": {
        "sensor_module": {"l3gd20": {"noise_density": 0.0, "bias_instability": 0.0}}},
    "wheel diameters (measured, unequal)": {"wheels": {"diameters_mm": [114.0] * 4}},
    "motor CW/CCW asymmetry": {"motor": {"k_cw_ccw": [0.0] * 4, "friction_cw_ccw": [0.0] * 4}},
    "floor friction variation": {"tyre": {"floor_mu_sigma": 0.0}},
}


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def scenario_without(source: str) -> dict[str, Any]:
    """The default scenario with one source switched off."""
    text = importlib.resources.files("emulator.scenarios").joinpath("default.toml").read_text()
    return _merge(tomllib.loads(text), SOURCES[source])


# -- jobs ------------------------------------------------------------------------------
def rotate_job(n: int, speed: float, seed: int) -> dict[str, Any]:
    r = rotate_run(ROTATE_ANGLE, n, speed, 1.04, "left", seed=seed)
    return r.as_dict() | {"path_mm": [
        (_local(r.start_pose, s.true_x_m, s.true_y_m)) for s in r.samples[::5]]}


def turns_job(correction: float, speed: float, stop: str) -> dict[str, Any]:
    r = rotate(ROTATE_ANGLE, 4, speed, correction, seed=0, mode="turns", stop=stop)
    return {"errors_deg": r.errors_deg}


def square_job(source: str, direction: str, seed: int) -> dict[str, Any]:
    robot = one_robot(scenario_without(source), UNIT_SEED)
    run, _ = square_lap(robot, direction, seed, SQUARE_SIDE, SQUARE_SPEED)
    return {"ex_mm": run.ex_mm, "ey_mm": run.ey_mm}


def motion_jobs(only: str | None) -> list[tuple[str, Any, tuple[Any, ...]]]:
    jobs: list[tuple[str, Any, tuple[Any, ...]]] = []
    if only in (None, "rotate"):
        for n in ROTATE_NS:
            for v in ROTATE_SPEEDS:
                for s in range(ROTATE_SEEDS):
                    jobs.append(("rotate", (n, v, s), (n, v, s)))
        for t in TURNS:
            jobs.append(("turns", t, t))
    if only in (None, "square"):
        for src in SOURCES:
            for k, d in enumerate(_square_directions()):
                jobs.append(("square", (src, d, k), (src, d, k)))
    return jobs


MOTION_FNS = {"rotate": rotate_job, "turns": turns_job, "square": square_job}


def motion_cost(kind: str, args: tuple[Any, ...]) -> float:
    """Rough virtual seconds of a job, to start the long ones first."""
    if kind == "rotate":
        n, v, _ = args
        return (2 * n - 1) * (7.0 * 50.0 / v + 0.5) + 12.0
    if kind == "turns":
        return 4 * (7.0 * 50.0 / args[1] + 0.5) + 12.0
    return 4 * SQUARE_SIDE / SQUARE_SPEED + 40.0


def _square_directions() -> list[str]:
    return ["cw"] * SQUARE_N + ["ccw"] * SQUARE_N


def _local(pose: tuple[float, float, float], x: float, y: float) -> tuple[float, float]:
    x0, y0, h0 = pose
    c, s = math.cos(h0), math.sin(h0)
    return ((c * (x - x0) + s * (y - y0)) * 1000.0, (-s * (x - x0) + c * (y - y0)) * 1000.0)


# -- sections --------------------------------------------------------------------------
def rotate_section(results: dict[tuple[str, Any], Any]) -> list[str]:
    out = [
        "## Rotation in place (section 5.5)",
        "",
        f"Procedure `rotate(theta_d, n, v)` (thesis 5.5.2; `robot-emu experiment rotate`): a fresh robot, "
        f"gyro calibration, then n cycles - one LEFT turn of theta_d = {ROTATE_ANGLE:g} deg, then "
        "(n - 1) times RIGHT theta_d and LEFT theta_d again - each turn followed by a brake and "
        "0.5 s at rest; correction factor 1.04. e_theta = final true heading - theta_d; (dx, dy) "
        f"the centre's displacement in the start frame (x forward, y left). Seeds 0-{ROTATE_SEEDS - 1} "
        "per row. The thesis's results (5.5.3) are withheld from this copy: the emulator predicts "
        "them.",
        "",
        "| n | v [mm/s] | e_theta per seed [deg] | mean abs e_theta [deg] | |(dx, dy)| per seed [mm] | "
        "mean |(dx, dy)| [mm] |",
        "|---|---|---|---|---|---|",
    ]
    table: dict[tuple[int, float], tuple[float, float]] = {}
    for n in ROTATE_NS:
        for v in ROTATE_SPEEDS:
            rs = [results[("rotate", (n, v, s))] for s in range(ROTATE_SEEDS)]
            e = [r["final_error_deg"] for r in rs]
            d = [math.hypot(*r["displacement_mm"]) for r in rs]
            me = sum(abs(x) for x in e) / len(e)
            md = sum(d) / len(d)
            table[(n, v)] = (me, md)
            out.append(f"| {n} | {v:g} | {', '.join(f'{x:+.2f}' for x in e)} | {me:.2f} | "
                       f"{', '.join(f'{x:.1f}' for x in d)} | {md:.1f} |")
    grows_n = all(table[(ROTATE_NS[-1], v)][0] > table[(ROTATE_NS[0], v)][0] for v in ROTATE_SPEEDS)
    grows_v = all(table[(n, ROTATE_SPEEDS[-1])][0] > table[(n, ROTATE_SPEEDS[0])][0] for n in ROTATE_NS)
    wander_n = all(table[(ROTATE_NS[-1], v)][1] > table[(ROTATE_NS[0], v)][1] for v in ROTATE_SPEEDS)
    t104 = results[("turns", 1.04)]["errors_deg"]
    t100 = results[("turns", 1.0)]["errors_deg"]
    out += [
        "",
        "Trend checks (the thesis's qualitative findings):",
        "",
        f"- mean |e_theta| grows with n (n = {ROTATE_NS[0]} -> {ROTATE_NS[-1]}, at each speed): "
        f"**{'yes' if grows_n else 'no'}**",
        f"- mean |e_theta| grows with speed ({ROTATE_SPEEDS[0]:g} -> {ROTATE_SPEEDS[-1]:g} mm/s, at each n): "
        f"**{'yes' if grows_v else 'no'}**",
        f"- the centre wanders further with n: **{'yes' if wander_n else 'no'}**",
        "",
        "Why: over a cycle (turn back, turn again) the systematic part of a turn's error "
        "cancels - the gyro's scale factor and the coast after the stop act alike on the turn "
        "and on the turn back - so what accumulates with n is random: the gyro's noise, bias "
        "residual and wander over the run's time (a run of 10 cycles at 50 mm/s lasts about "
        "2.5 min), and the floor, which varies each turn's coast and moves the centre (a random "
        "walk, docs/plant.md). Not reproduced: the growth of the error with speed. This host "
        "slows into each turn's target (`--stop ramped`, the default), so the coast hardly "
        "depends on the speed. With the thesis's stop (`--stop thesis`: full speed, short brake "
        "at the target) the coast grows with speed, but the gyro scale error of -2 % was set "
        "(docs/sensors.md) so that the correction 1.04 makes the *ramped* turns right: a single "
        "90 deg turn with the thesis's stop ends 1.6 deg short at 50 mm/s and 0.1 deg short at "
        "200 mm/s (seed 0), an error that shrinks with speed. Matching both would mean fitting "
        "the scale error to the rotation results, which this section must predict, so it is "
        "left as it is.",
        "",
        "Independent turns (`--independent-turns`, 4 x LEFT 90 deg at 50 mm/s, seed 0), error of each "
        "turn alone, with the thesis's correction factor and without:",
        "",
        "| correction | errors per turn [deg] |",
        "|---|---|",
        f"| 1.04 (thesis) | {', '.join(f'{v:+.2f}' for v in t104)} |",
        f"| 1.0 (none) | {', '.join(f'{v:+.2f}' for v in t100)} |",
        "",
        "![centre wander](img/rotate.png)",
    ]
    return out


def rotate_plot(results: dict[tuple[str, Any], Any], path: Path) -> None:
    from emulator.experiments.plots import _pyplot

    plt = _pyplot()
    fig, axes = plt.subplots(1, len(ROTATE_SPEEDS), figsize=(12, 5.5))
    n = ROTATE_NS[-1]
    for ax, v in zip(axes, ROTATE_SPEEDS, strict=True):
        for s in range(ROTATE_SEEDS):
            r = results[("rotate", (n, v, s))]
            color = f"C{s}"
            ax.plot([p[0] for p in r["path_mm"]], [p[1] for p in r["path_mm"]], color=color,
                    lw=0.7, alpha=0.5)
            cyc = r["cycles"]
            ax.plot([0.0] + [c["displacement_mm"][0] for c in cyc],
                    [0.0] + [c["displacement_mm"][1] for c in cyc], "o-", color=color, ms=3,
                    label=f"seed {s}: e_theta {r['final_error_deg']:+.1f} deg")
            last = cyc[-1]["displacement_mm"]
            ax.annotate(f"n={n}", last, fontsize=7, color=color, xytext=(3, 3),
                        textcoords="offset points")
        ax.plot([0.0], [0.0], "k+", ms=12)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{n} cycles of +-{ROTATE_ANGLE:g} deg at {v:g} mm/s")
        ax.set_xlabel("dx [mm]")
        ax.set_ylabel("dy [mm]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Centre of the robot over the rotation cycles (dots: at the target after each cycle)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


def _umbmark_all_on(results: dict[tuple[str, Any], Any]) -> Any:
    runs = []
    for k, d in enumerate(_square_directions()):
        e = results[("square", (ALL_ON, d, k))]
        runs.append(UmbmarkRun(d, e["ex_mm"], e["ey_mm"]))
    return umbmark(runs)


def _spread(u: Any, direction: str, centre: tuple[float, float]) -> float:
    """RMS distance of a direction's end points from their centre of gravity."""
    pts = [(r.ex_mm, r.ey_mm) for r in u.runs if r.direction == direction]
    return math.sqrt(sum((x - centre[0]) ** 2 + (y - centre[1]) ** 2 for x, y in pts) / len(pts))


def square_section(results: dict[tuple[str, Any], Any]) -> list[str]:
    base = _umbmark_all_on(results)
    out = [
        "## The square, UMBmark (section 5.6)",
        "",
        f"Procedure `square(side, n, v)` (thesis 5.6.2; `robot-emu experiment square`): side "
        f"{SQUARE_SIDE:g} mm at {SQUARE_SPEED:g} mm/s, one lap per run, n runs CW then n CCW, "
        "each on a fresh start of **the same robot** (the scenario's `unit_seed`, here "
        f"{UNIT_SEED}: the gyro's scale factor and the other manufacturing draws are the same "
        "every run) with the sensors calibrated before the run; each run's own randomness "
        f"(turn-on bias, noise, bias wander, floor) from its seed, 0-{2 * SQUARE_N - 1}. "
        "(ex, ey) = return position - start, in the start frame (x forward, y left). The "
        "thesis's results (5.6.3) are withheld from this copy.",
        "",
        "| direction | seed | ex [mm] | ey [mm] |",
        "|---|---|---|---|",
    ]
    for k, r in enumerate(base.runs):
        out.append(f"| {r.direction.upper()} | {k} | {r.ex_mm:.1f} | {r.ey_mm:.1f} |")
    out += [
        "",
        f"Centres of gravity: CW ({base.centre_cw_mm[0]:.1f}, {base.centre_cw_mm[1]:.1f}) mm, "
        f"r_cw = {base.r_cw_mm:.1f} mm; CCW ({base.centre_ccw_mm[0]:.1f}, "
        f"{base.centre_ccw_mm[1]:.1f}) mm, r_ccw = {base.r_ccw_mm:.1f} mm; "
        f"E_max,syst = {base.e_max_syst_mm:.1f} mm. Spread (RMS distance of the end points from "
        f"their centre of gravity): CW {_spread(base, 'cw', base.centre_cw_mm):.1f} mm, CCW "
        f"{_spread(base, 'ccw', base.centre_ccw_mm):.1f} mm.",
        "",
        "![UMBmark end points](img/square.png)",
        "",
        "### Error budget",
        "",
        "Each source switched off alone (scenario keys: `SOURCES` in `docs/fidelity_motion.py`) "
        "and the first run of each direction repeated with the same seed, so the difference "
        "(off - on) is that source's contribution to that run's end point, not the runs' scatter. "
        "A systematic source moves every run of a direction alike, so its contribution is its "
        "share of the centre of gravity; a random one differs from run to run (a share of the "
        "spread).",
        "",
        "| switched off | CW run (seed 0) [mm] | its change [mm] | CCW run "
        f"(seed {SQUARE_N}) [mm] | its change [mm] |",
        "|---|---|---|---|---|",
    ]
    ref = {d: results[("square", (ALL_ON, d, k))] for d, k in _paired()}
    out.append(f"| (none: all on) | ({ref['cw']['ex_mm']:.1f}, {ref['cw']['ey_mm']:.1f}) | - | "
               f"({ref['ccw']['ex_mm']:.1f}, {ref['ccw']['ey_mm']:.1f}) | - |")
    for src in SOURCES:
        if src == ALL_ON:
            continue
        cells = []
        for d, k in _paired():
            e = results[("square", (src, d, k))]
            cx, cy = e["ex_mm"] - ref[d]["ex_mm"], e["ey_mm"] - ref[d]["ey_mm"]
            cells.append(f"({e['ex_mm']:.1f}, {e['ey_mm']:.1f}) | ({-cx:+.1f}, {-cy:+.1f}), "
                         f"{math.hypot(cx, cy):.1f}")
        out.append(f"| {src} | {' | '.join(cells)} |")
    out += ["", "(\"its change\" is the source's contribution, on - off, and its size.)", ""]
    ranked = {}
    for d, k in _paired():
        sizes = []
        for src in SOURCES:
            if src != ALL_ON:
                e = results[("square", (src, d, k))]
                sizes.append((math.hypot(e["ex_mm"] - ref[d]["ex_mm"], e["ey_mm"] - ref[d]["ey_mm"]), src))
        ranked[d] = ", ".join(f"{name} {size:.0f} mm" for size, name in sorted(sizes, reverse=True))
    out += [
        f"Largest contributions, CW: {ranked['cw']}; CCW: {ranked['ccw']}. The systematic sources "
        "(the unit's gyro scale factor, the wheel diameters, the motor asymmetry) set the centres "
        "of gravity; the random ones (gyro noise and wander, the floor) the spread about them, "
        "now smaller than the centres' distance from the start: the runs cluster, as UMBmark "
        "expects. The contributions do not add exactly (the sources interact through the "
        "heading: a turn's error rotates everything driven after it).",
        "",
    ]
    out += MECHANISMS
    return out


MECHANISMS = [
    "Which mechanism is the same every run and which is random, decided from physics "
    "(what the emulator does):",
    "",
    "- **Gyro scale factor: the same every run.** A property of the chip (and of its "
    "mounting), fixed when the robot is built; only a temperature change moves it (0.02 %/degC, "
    "negligible at a constant room temperature). The emulator used to draw it per seed, i.e. "
    "a different robot for every run: a 1 % draw turns each 90 deg turn 0.9 deg wrong and "
    "moves the end of a 900 mm lap by some 85 mm, which was the +-40 mm scatter. Now one "
    "unit per experiment (`unit_seed`, docs/sensors.md). Its dependence on rate and direction "
    "is not modelled: the datasheet's non-linearity (0.2 % of full scale) is below the unit's "
    "1 % draw and no CW/CCW figure is given; every turn here runs at one rate anyway. In "
    "UMBmark terms it acts as Borenstein's type-A error (every turn too short or too long in "
    "both directions, like an error in the wheelbase).",
    "- **Gyro turn-on bias: random per run, and calibrated out.** The calibration before each "
    "run (1000 samples, 10 s) leaves a residual of noise_density x sqrt(bandwidth / 1000) = "
    "0.03 x sqrt(47.5 / 1000), about 0.007 dps, i.e. 0.6 deg over a 90 s lap: a random part. The calibration length sets it "
    "(sqrt(N)); a longer calibration shrinks only this term.",
    "- **Gyro white noise and bias wander: random per run** (angle random walk, Gauss-Markov "
    "wander, table 5.4).",
    "- **Stop overshoot of a 90 deg turn: systematic at a given speed,** set by the inertia "
    "and the brake (the host's correction 1.04 absorbs its mean at 50 mm/s); its random part "
    "comes from the floor under the turn.",
    "- **Wheel diameters: the same every run** (the measured 113.3 / 114.1 / 114.3 / 114.3 mm): "
    "the robot drives a slight arc on every side, Borenstein's type-B error (curving one way "
    "adds to the turns of one direction and takes from the other).",
    "- **Motor CW/CCW asymmetry: the same every run** (brush position, one motor type): every "
    "leg from rest to rest turns the robot the same way (docs/plant.md).",
    "- **Floor friction: random per run** (the robot never lands on the same spots): it moves "
    "the centre of each turn and varies how far the turn coasts.",
]


def square_plot(results: dict[tuple[str, Any], Any], path: Path) -> None:
    from emulator.experiments.plots import plot_umbmark

    path.parent.mkdir(parents=True, exist_ok=True)
    plot_umbmark(_umbmark_all_on(results), path,
                 f"UMBmark {SQUARE_SIDE:g} mm at {SQUARE_SPEED:g} mm/s, {SQUARE_N} runs each way, "
                 f"one robot (unit {UNIT_SEED})")

