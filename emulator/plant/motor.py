"""Pololu 37D 67:1 brushed DC gearmotor, quasi-static electrical + rigid mechanical model.

Constants (hardware.md section 3): at 12 V about 150 rpm free, 0.3 A free, 5 A stall,
about 1.4 N m stall torque. The derived constants below reproduce those figures:
free speed (12 - 0.3 * 2.4) / 0.0107 / 67 = 15.7 rad/s = 150 rpm; stall 12 / 2.4 = 5 A;
stall torque 0.0107 * 5 * 67 * 0.40 = 1.43 N m.

The winding inductance is left out (A): L/R of a motor this size is well below 1 ms,
so the current follows the voltage within one physics step, and an explicit
electrical state would force a much smaller step.
"""

from __future__ import annotations

from dataclasses import dataclass

RESISTANCE_OHM = 2.4          # hardware.md sec 3, derived (A): 12 V / 5 A stall
KE_V_S_RAD = 0.0107           # hardware.md sec 3, derived (A); Kt = Ke in SI units
FRICTION_NM = 0.0032          # hardware.md sec 3, derived (A): Kt * 0.3 A free current
GEAR_RATIO = 67.0             # hardware.md sec 3 (T): 67:1
GEAR_EFFICIENCY = 0.40        # hardware.md sec 3 (A): about 40 % near stall; used at all loads
ROTOR_INERTIA_KG_M2 = 1.0e-6  # (A) order of magnitude of a 37 mm can motor's rotor
# Friction is smoothed below this motor speed so the wheel comes to rest without
# chattering around zero under explicit integration (A, numerical).
FRICTION_SMOOTHING_RAD_S = 20.0


@dataclass(frozen=True, slots=True)
class MotorConstants:
    resistance_ohm: float = RESISTANCE_OHM
    ke_v_s_rad: float = KE_V_S_RAD
    friction_nm: float = FRICTION_NM
    gear_ratio: float = GEAR_RATIO
    gear_efficiency: float = GEAR_EFFICIENCY
    rotor_inertia_kg_m2: float = ROTOR_INERTIA_KG_M2


class GearMotor:
    """Electrical and torque relations of one gearmotor, in wheel-side units.

    Kept as plain float attributes so the wheel's hot loop can copy them into locals.
    """

    __slots__ = ("r_ohm", "ke", "ke_wheel", "friction_nm", "ratio", "eff", "torque_gain",
                 "friction_wheel_nm", "omega_eps_wheel", "reflected_inertia_kg_m2")

    def __init__(self, c: MotorConstants = MotorConstants()) -> None:
        self.r_ohm = c.resistance_ohm
        self.ke = c.ke_v_s_rad
        self.ratio = c.gear_ratio
        self.eff = c.gear_efficiency
        self.friction_nm = c.friction_nm
        # back-EMF per wheel rad/s, and wheel torque per ampere
        self.ke_wheel = c.ke_v_s_rad * c.gear_ratio
        self.torque_gain = c.ke_v_s_rad * c.gear_ratio * c.gear_efficiency
        self.friction_wheel_nm = c.friction_nm * c.gear_ratio * c.gear_efficiency
        self.omega_eps_wheel = FRICTION_SMOOTHING_RAD_S / c.gear_ratio
        self.reflected_inertia_kg_m2 = c.rotor_inertia_kg_m2 * c.gear_ratio**2

    def current_a(self, terminal_v: float, omega_wheel_rad_s: float, extra_r_ohm: float = 0.0) -> float:
        """Armature current for a driven terminal voltage (averaged PWM)."""
        return (terminal_v - self.ke_wheel * omega_wheel_rad_s) / (self.r_ohm + extra_r_ohm)

    def wheel_torque_nm(self, current_a: float, omega_wheel_rad_s: float) -> float:
        """Torque at the output shaft: motor torque minus friction, through the gearbox."""
        x = omega_wheel_rad_s / self.omega_eps_wheel
        if x > 1.0:
            x = 1.0
        elif x < -1.0:
            x = -1.0
        return self.torque_gain * current_a - self.friction_wheel_nm * x
