"""Maxim MAX4562 I2C-controlled analog switch, used as a bus branch selector.

Not a multiplexer and not a register chip: after its address the MAX4562
takes command bytes only (hardware.md section 4). Bits 7:6 = 10 SWITCHSET
(bits 5:0, 1 = switch closed), 11 MODESET (soft/hard switching, stored, no
effect here), 00/01 no operation. It cannot be read: a read address is not
acknowledged (A). Power-up: all switches open.

Branch b connects through switch bits 2b (SCL) and 2b+1 (SDA) (A); a branch
is on the bus only when both of its lines are closed. A switch element can be
stuck closed (a fault) and then stays closed whatever is written.
"""

from __future__ import annotations

from emulator.bus import I2CDevice

BASE_ADDRESS = 0x4C
SWITCHSET = 0x80
MODESET = 0xC0
BRANCHES = 3


def branch_bits(branch: int) -> int:
    """The SWITCHSET data bits that close ``branch`` (SDA and SCL)."""
    return 3 << (2 * branch)


class MAX4562(I2CDevice):
    def __init__(self) -> None:
        self.switches = 0
        self.mode = 0
        self.stuck_closed = 0  # switch bits forced closed by a fault
        self.powered = True
        self.commands = 0

    def reset(self) -> None:
        self.switches = 0
        self.mode = 0

    def stick_branch_closed(self, branch: int) -> None:
        self.stuck_closed |= branch_bits(branch)

    def branch_closed(self, branch: int) -> bool:
        bits = branch_bits(branch)
        return (self.switches | self.stuck_closed) & bits == bits

    def i2c_address(self, read: bool) -> bool:
        return self.powered and not read

    def i2c_write(self, data: bytes) -> None:
        for b in data:
            self.commands += 1
            op = b & 0xC0
            if op == SWITCHSET:
                self.switches = b & 0x3F
            elif op == MODESET:
                self.mode = b & 0x3F
