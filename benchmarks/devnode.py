"""Transactions per second through the emulated /dev/i2c-1 (umockdev), from other processes.

A served Emulator (wall-clock paced, as ``robot-emu serve``) answers clients
that run as separate programs:

- ``c rdwr``: a C program, one I2C_RDWR per transaction (IDENTIFY: 3-byte
  write + 9-byte read at the motor controller), the host's usual exchange;
- ``c smbus``: a C program, I2C_SMBUS read byte data at the AS1540 (0x48);
- ``smbus2``: Python smbus2, read_byte_data at 0x48.

Each figure is printed with the wire-time limit of the same transaction at
100 kHz. A real Pi at 100 kHz manages about 400-600 short transactions per
second; the emulated bus is also paced to real wire time, so it cannot beat
the 100 kHz limit. ``--unpaced`` drops that limit to show umockdev's own cost.

Usage: python benchmarks/devnode.py [--count N] [--unpaced]
"""

from __future__ import annotations

import argparse
import pathlib
import subprocess
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from emulator.devnode.cli import wait_booted  # noqa: E402
from emulator.devnode.robot import ServedRobot  # noqa: E402

C_CLIENT = r"""
#include <stdio.h>
#include <stdlib.h>
#include <fcntl.h>
#include <time.h>
#include <sys/ioctl.h>
#include <linux/i2c.h>
#include <linux/i2c-dev.h>

static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + t.tv_nsec * 1e-9; }

int main(int argc, char **argv)
{
    int n = atoi(argv[1]), mode_smbus = argc > 2, fd = open("/dev/i2c-1", O_RDWR), bad = 0;
    unsigned char w[3] = {1, 0, 1}, r[9];
    struct i2c_msg m[2] = {{0x10, 0, 3, w}, {0x10, I2C_M_RD, 9, r}};
    struct i2c_rdwr_ioctl_data d = {m, 2};
    union i2c_smbus_data data;
    struct i2c_smbus_ioctl_data s = {I2C_SMBUS_READ, 0, I2C_SMBUS_BYTE_DATA, &data};
    if (mode_smbus) ioctl(fd, I2C_SLAVE, 0x48);
    double t0 = now();
    for (int i = 0; i < n; i++)
        bad += (mode_smbus ? ioctl(fd, I2C_SMBUS, &s) : ioctl(fd, I2C_RDWR, &d)) < 0;
    printf("%f %d\n", n / (now() - t0), bad);
    return 0;
}
"""

SMBUS2_CLIENT = """
import sys, time, smbus2
n = int(sys.argv[1]); b = smbus2.SMBus(1); t0 = time.monotonic()
for _ in range(n):
    b.read_byte_data(0x48, 0)
print(n / (time.monotonic() - t0), 0)
"""


def wire_limit(bus, writes: list[int], reads: list[int]) -> float:
    """Transactions/s if only wire time counted (each message with its own START/STOP)."""
    ns = sum(bus.message_time_ns(n) for n in writes + reads)
    return 1e9 / ns


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=2000, help="transactions per client")
    ap.add_argument("--unpaced", action="store_true", help="do not hold clients to the wire time")
    args = ap.parse_args()

    from emulator.emulator import Emulator

    emu = Emulator(seed=0)
    bus = emu.bus.i2c_bus
    wait_booted(bus, emu.clock)
    with tempfile.TemporaryDirectory() as tmp:
        exe = pathlib.Path(tmp) / "bench"
        src = pathlib.Path(tmp) / "bench.c"
        src.write_text(C_CLIENT)
        subprocess.run(["gcc", "-O2", "-o", str(exe), str(src)], check=True)
        clients = [
            ("c rdwr (IDENTIFY 3 w + 9 r)", [str(exe), str(args.count)], wire_limit(bus, [3], [9])),
            ("c smbus read byte data", [str(exe), str(args.count), "smbus"], wire_limit(bus, [1], [1])),
            ("smbus2 read_byte_data", [sys.executable, "-c", SMBUS2_CLIENT, str(args.count)],
             wire_limit(bus, [1], [1])),
        ]
        with ServedRobot.from_emulator(emu) as robot:
            if args.unpaced:
                robot.pacer.max_lead_s = float("inf")
            print(f"emulated /dev/i2c-1, {args.count} transactions per client"
                  f"{' (unpaced)' if args.unpaced else ''}")
            for name, argv, limit in clients:
                out = subprocess.run(argv, env=robot.env(), capture_output=True, text=True, check=True)
                rate, failures = out.stdout.split()
                print(f"  {name:<30} {float(rate):8.0f} transactions/s  "
                      f"(100 kHz wire limit {limit:5.0f}/s; {failures} failed)")
    print("  real Raspberry Pi at 100 kHz: about 400-600 short transactions/s")


if __name__ == "__main__":
    main()
