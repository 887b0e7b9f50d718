"""Register-level models of the chips on the sensor module's internal I2C bus."""
