"""The explanations of docs/fidelity.md's rotation and square sections (prose, for
docs/fidelity_motion.py): what the emulator's physics does and why, with the numbers measured
on the plant."""

from __future__ import annotations

ROTATION_WHY = [
    "Why the error grows with speed (physics, measured on the plant; docs/plant.md, "
    "docs/sensors.md). The thesis's host turns at the commanded wheel speed until the "
    "filter's angle reaches the target, then brakes (it had no stopping algorithm: \"one "
    "would have to implement a suitable algorithm for stopping the robot at the point\", "
    "thesis 5.4.3). Three things carry the robot past the moment its true heading reached "
    "the stop angle, each growing with the turn rate at the stop (11.8 / 24 / 50 dps at "
    "50 / 100 / 200 mm/s wheel speed):",
    "",
    "- the loop's sampling: the estimate crosses the target between two 10 ms ticks, on "
    "average half a tick late (0.06 / 0.12 / 0.25 deg);",
    "- the gyroscope's digital low-pass (L3GD20, DR = 00, BW = 00: 12.5 Hz cut-off, a lag of "
    "1 / (2 pi 12.5 Hz) = 12.7 ms, new in this version): the measured angle trails the true "
    "one by rate x 12.7 ms (0.15 / 0.3 / 0.64 deg);",
    "- the braking: the short brake (open loop, terminals shorted) stops the wheels, but the "
    "body's yaw and the wheels' reflected inertia coast on while the tyres slide; measured "
    "coast from the brake command to rest 0.14 / 0.44 / 1.36 deg (grows about as v^1.6: "
    "kinetic energy against friction and the back-EMF brake).",
    "",
    "Together about 0.4 / 0.9 / 2.3 deg past the stop angle (mean over seeds 0-5 with the "
    "unit's scale draw off: 0.41 deg at 50 mm/s, 0.92 at 100). The gyro's z scale error is "
    "set from the thesis's own correction factor, found experimentally on its host: with "
    "1.04 a turn is right when 1.04 (1 + s) (90 deg - overshoot) = 90 deg, i.e. s = -3.4 % "
    "with the 0.41 deg overshoot at 50 mm/s (the speed of the thesis's repeated runs; with "
    "the overshoot at 100 mm/s it would be -2.9 %; docs/sensors.md). So a turn at 50 mm/s ends "
    "on target on average, and faster turns end past it by the growth of the overshoot: the "
    "error grows with speed. No rotation result was used.",
    "",
    "Why this project's host (`--stop ramped`) shows no growth: it slows into the target down "
    "to its creep speed of 12 mm/s (3.7 dps at the stop, whatever the cruise speed), then sets "
    "zero speeds and lets the controller's speed loops stop the wheels. Their integrators hold "
    "the position lag they built up against the tyres' sideways friction (a turn in place "
    "needs most of the motors' torque), and unwinding it carries each turn about 1.3 deg on "
    "(1.31 / 1.28 / 1.28 deg at 50 / 100 / 200 mm/s, seed 0): a constant overshoot, not a "
    "growing one. The previous scale error (-2 %) had been set for that host (1.04 x 0.98 "
    "stopped turns 1.7 deg early, and the unwinding brought them back), which is why the "
    "thesis's stop then ended 1.6 deg short at 50 mm/s: the shortfall was the missing "
    "unwinding (the short brake discards the integrators), not an unexplained loss. With "
    "the scale error now taken from the thesis's host, this project's host overturns by "
    "0.7-0.9 deg per 90 deg turn with the thesis's 1.04 (table above, `ramped`); the default "
    "`robot-emu run` (this host, 100 mm/s) stays within the thesis's goal.",
    "",
    "Why it grows with the cycles: each turn is measured from a restarted filter, and the "
    "turns alternate, so a turn's systematic overshoot is not summed - the robot ends one "
    "overshoot past the target after any number of cycles. What adds up is what differs "
    "between the two directions. (1) The gyro's bias left after the calibration (its "
    "residual and its wander since, a few 0.01 dps, random per run): a LEFT turn of duration "
    "T stops b T early and a RIGHT turn b T late, so every cycle moves the robot by -2 b T, "
    "the same way all run long: the error grows in proportion to n (the per-seed slopes, "
    "e.g. -0.65 deg per cycle for seed 5 at 50 mm/s, b = 0.04 dps), by an amount that "
    "shrinks with speed (T = 7.6 s at 50 mm/s, 1.8 s at 200 mm/s). That is why at n = 10 the "
    "spread is largest at 50 mm/s and the mean |e_theta| does not grow from 50 to 100 mm/s "
    "while the signed mean - the systematic overshoot - still does. (2) The floor under each "
    "brake (a random walk). (3) The motors' CW/CCW asymmetry: they are mounted mirrored, so "
    "turning LEFT drives all four shafts CW and turning RIGHT all four CCW, and the short "
    "brake stops the two directions a little differently; measured small (drift per cycle "
    "at 200 mm/s -0.01 +- 0.03 deg): most of the coast is the body sliding on wheels that "
    "have already stopped, which the motors do not see. The centre wanders as a random walk "
    "over the turns (the floor, docs/plant.md), by the sliding distance, alike at every speed.",
    "",
    "Considered and not modelled, with numbers: the gyro's non-linearity (0.2 % of full scale "
    "typical, L3GD20 datasheet: 0.5 dps at 250 dps). For a smooth bow that vanishes at zero "
    "rate (the calibration removes the offset) the deviation scales as (rate / full scale)^2: "
    "0.02 dps at 50 dps, 0.04 % of the rate, under 0.04 deg per 90 deg turn and under 0.1 deg "
    "of CW/CCW difference per cycle at 200 mm/s - below the floor's random part; the datasheet "
    "gives no shape and no CW/CCW figure. Rate-dependent sideways slip of the tyres: it moves "
    "the centre, but the gyro measures the body's rotation whatever the tyres do, so it does "
    "not enter the heading at the stop except through the coast (modelled by the tyres). "
    "The motors' and speed loops' lag: it sets the ramped stop's unwinding above; under the "
    "thesis's stop the brake is open loop.",
]


MECHANISMS = [
    "Which mechanism is the same every run and which is random, decided from physics "
    "(what the emulator does):",
    "",
    "- **Gyro scale factor: the same every run.** A property of the chip (and of its "
    "mounting), fixed when the robot is built; only a temperature change moves it (0.02 %/degC, "
    "negligible at a constant room temperature). Two parts in the emulator: the type's mean "
    "z error (-3.4 %, the value the thesis's correction 1.04 implies for its host, "
    "docs/sensors.md) and the unit's own draw (sigma 1 %, here unit 0's). Switching the mean "
    "off leaves the host's 1.04 to over-correct every turn by about 3.5 deg, so its row in "
    "the budget is what the correction factor cancels (over 100 mm), not an error of the "
    "robot as the thesis ran it. Drawing it per run "
    "would make every run another robot: a 1 % draw turns each 90 deg turn 0.9 deg wrong and "
    "moves the end of a 900 mm lap by some 85 mm. In UMBmark terms it is Borenstein's type-A "
    "error (every turn too short or too long in both directions, like an error in the "
    "wheelbase). Its dependence on rate and direction is not modelled (the non-linearity, "
    "0.2 % of full scale, gives under 0.05 deg per turn at these rates, section 5.5 above).",
    "- **Gyro turn-on bias: random per run, and calibrated out.** The calibration before each "
    "run (1000 samples, 10 s) leaves a residual of noise_density x sqrt(bandwidth / 1000) = "
    "0.03 x sqrt(47.5 / 1000), about 0.007 dps, i.e. 0.6 deg over a 90 s lap: a random part. The calibration length sets it "
    "(sqrt(N)); a longer calibration shrinks only this term.",
    "- **Gyro white noise and bias wander: random per run** (angle random walk, Gauss-Markov "
    "wander, table 5.4).",
    "- **Stop overshoot of a 90 deg turn: systematic at a given speed,** set by the loop's "
    "tick, the gyro's low-pass lag and the coast after the brake (0.4 deg at 50 mm/s, section "
    "5.5 above; the correction 1.04 with the scale error absorbs it at this speed); its random "
    "part comes from the floor under the brake.",
    "- **Wheel diameters: the same every run** (the measured 113.3 / 114.1 / 114.3 / 114.3 mm): "
    "the robot drives a slight arc on every side, Borenstein's type-B error (curving one way "
    "adds to the turns of one direction and takes from the other).",
    "- **Motor CW/CCW asymmetry: the same every run** (brush position, one motor type): every "
    "leg from rest to rest turns the robot the same way (docs/plant.md).",
    "- **Floor friction: random per run** (the robot never lands on the same spots): it moves "
    "the centre of each turn and varies how far the turn coasts.",
]
