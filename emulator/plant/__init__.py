"""The robot's drive train: motors, H-bridges, current sensors, ADC, encoders, wheels."""
