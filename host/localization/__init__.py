"""Localization: wheel odometry, gyro calibration, the Madgwick filter and the pose methods."""

from host.localization.calibration import GyroCalibration, calibrate_from_samples, calibrate_gyro
from host.localization.madgwick import Madgwick
from host.localization.odometry import OdometryStep, WheelOdometry, arc_displacement, count_delta
from host.localization.pose import Pose, PoseEstimator, PoseMethod, Segment, wrap_angle

__all__ = [
    "GyroCalibration",
    "Madgwick",
    "OdometryStep",
    "Pose",
    "PoseEstimator",
    "PoseMethod",
    "Segment",
    "WheelOdometry",
    "arc_displacement",
    "calibrate_from_samples",
    "calibrate_gyro",
    "count_delta",
    "wrap_angle",
]
