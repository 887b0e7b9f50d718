"""Firmware models of the robot's two I2C slave modules."""
