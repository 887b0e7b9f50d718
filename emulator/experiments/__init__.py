"""The thesis's experiments, run by the host software on the emulated robot."""
