"""Power module: battery, undervoltage cutoff, host-switched module rails."""
