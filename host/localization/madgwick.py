"""Madgwick's 2010 gradient-descent orientation filter, IMU version (gyroscope + accelerometer).

Follows Madgwick's reference C code (MadgwickAHRS.c, ``MadgwickAHRSupdateIMU``)
with an exact square root instead of the fast inverse square root, in double
precision. Quaternion order (w, x, y, z); it rotates body-frame vectors into
the earth frame, so a positive z rate increases the yaw.
"""

from __future__ import annotations

import math

from host.robot_constants import LOOP_RATE_HZ, MADGWICK_BETA

Quaternion = tuple[float, float, float, float]
Vector3 = tuple[float, float, float]


class Madgwick:
    def __init__(
        self,
        beta: float = MADGWICK_BETA,
        sample_rate_hz: float = LOOP_RATE_HZ,
        quaternion: Quaternion = (1.0, 0.0, 0.0, 0.0),
    ) -> None:
        if sample_rate_hz <= 0:
            raise ValueError(f"sample_rate_hz must be positive, got {sample_rate_hz!r}")
        if beta < 0:
            raise ValueError(f"beta must not be negative, got {beta!r}")
        self.beta = float(beta)
        self.sample_rate_hz = float(sample_rate_hz)
        self._q: Quaternion = _normalised(quaternion)

    def reset(self, quaternion: Quaternion = (1.0, 0.0, 0.0, 0.0)) -> None:
        """Restart the filter (the thesis does this before every turn in place)."""
        self._q = _normalised(quaternion)

    @property
    def quaternion(self) -> Quaternion:
        return self._q

    @property
    def yaw_rad(self) -> float:
        w, x, y, z = self._q
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))

    @property
    def roll_rad(self) -> float:
        w, x, y, z = self._q
        return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))

    @property
    def pitch_rad(self) -> float:
        w, x, y, z = self._q
        return math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))

    def update(self, gyro_rad_s: Vector3, accel: Vector3, dt_s: float | None = None) -> Quaternion:
        """One filter step. ``accel`` in any unit (it is normalised); all zeros skips the
        correction. ``dt_s`` defaults to 1 / sample_rate_hz."""
        # unpacked, then converted: compiled, a generator here is a Python-level iterator
        # on every tick of the motion loop
        gx, gy, gz = gyro_rad_s
        ax, ay, az = accel
        gx, gy, gz = float(gx), float(gy), float(gz)
        ax, ay, az = float(ax), float(ay), float(az)
        dt = 1.0 / self.sample_rate_hz if dt_s is None else float(dt_s)
        q0, q1, q2, q3 = self._q

        # rate of change of the quaternion from the gyroscope: 0.5 q (x) (0, w)
        qd0 = 0.5 * (-q1 * gx - q2 * gy - q3 * gz)
        qd1 = 0.5 * (q0 * gx + q2 * gz - q3 * gy)
        qd2 = 0.5 * (q0 * gy - q1 * gz + q3 * gx)
        qd3 = 0.5 * (q0 * gz + q1 * gy - q2 * gx)

        a_norm = math.sqrt(ax * ax + ay * ay + az * az)
        if a_norm > 0.0:
            ax, ay, az = ax / a_norm, ay / a_norm, az / a_norm
            _2q0, _2q1, _2q2, _2q3 = 2.0 * q0, 2.0 * q1, 2.0 * q2, 2.0 * q3
            _4q0, _4q1, _4q2 = 4.0 * q0, 4.0 * q1, 4.0 * q2
            _8q1, _8q2 = 8.0 * q1, 8.0 * q2
            q0q0, q1q1, q2q2, q3q3 = q0 * q0, q1 * q1, q2 * q2, q3 * q3
            # gradient of the objective function, J^T f (Madgwick 2010, eq. 25-26, 34)
            s0 = _4q0 * q2q2 + _2q2 * ax + _4q0 * q1q1 - _2q1 * ay
            s1 = (_4q1 * q3q3 - _2q3 * ax + 4.0 * q0q0 * q1 - _2q0 * ay - _4q1
                  + _8q1 * q1q1 + _8q1 * q2q2 + _4q1 * az)
            s2 = (4.0 * q0q0 * q2 + _2q0 * ax + _4q2 * q3q3 - _2q3 * ay - _4q2
                  + _8q2 * q1q1 + _8q2 * q2q2 + _4q2 * az)
            s3 = 4.0 * q1q1 * q3 - _2q1 * ax + 4.0 * q2q2 * q3 - _2q2 * ay
            s_norm = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2 + s3 * s3)
            if s_norm > 0.0:
                b = self.beta / s_norm
                qd0 -= b * s0
                qd1 -= b * s1
                qd2 -= b * s2
                qd3 -= b * s3

        self._q = _normalised((q0 + qd0 * dt, q1 + qd1 * dt, q2 + qd2 * dt, q3 + qd3 * dt))
        return self._q


def _normalised(q: Quaternion) -> Quaternion:
    w, x, y, z = q
    w, x, y, z = float(w), float(x), float(y), float(z)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if n == 0.0:
        raise ValueError("quaternion of zero norm")
    return (w / n, x / n, y / n, z / n)
