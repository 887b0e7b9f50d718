"""The switched branches of the sensor module's internal bus.

Twelve VCNL4020s share address 0x13; each sits on one SDA/SCL branch that a
MAX4562 connects to the internal bus. ``BranchBus`` puts one proxy device on
the main bus per branch address; when the master addresses it, every device
on a currently closed branch sees the transfer, exactly as on copper: all of
them receive the writes, an address is acknowledged if any of them pulls ACK,
and read bytes are the wired-AND of all their answers (open-drain SDA).
"""

from __future__ import annotations

from emulator.bus import I2CBus, I2CDevice
from emulator.chips.max4562 import MAX4562


class _BranchProxy(I2CDevice):
    def __init__(self, owner: BranchBus, addr: int) -> None:
        self.owner = owner
        self.addr = addr
        self.members: list[tuple[int, int, I2CDevice]] = []  # (switch, branch, device)
        self._active: list[I2CDevice] = []
        self._cache: dict[tuple[int, ...], list[I2CDevice]] = {}
        self.collisions = 0

    def i2c_address(self, read: bool) -> bool:
        switches = self.owner.switches
        # which devices are on the bus depends only on the switch states: cache by them
        key = tuple([sw.switches | sw.stuck_closed for sw in switches.values()])  # list: no generator
        connected = self._cache.get(key)
        if connected is None:
            connected = [d for sw, br, d in self.members if switches[sw].branch_closed(br)]
            self._cache[key] = connected
        self._active = [d for d in connected if d.i2c_address(read)]
        if len(self._active) > 1:
            self.collisions += 1
        return bool(self._active)

    def i2c_write(self, data: bytes) -> None:
        for d in self._active:
            d.i2c_write(data)

    def i2c_read(self, length: int) -> bytes:
        active = self._active
        if len(active) == 1:
            return active[0].i2c_read(length)
        acc = (1 << (8 * length)) - 1
        for d in active:
            acc &= int.from_bytes(d.i2c_read(length), "big")
        return acc.to_bytes(length, "big")

    def i2c_stop(self) -> None:
        for d in self._active:
            d.i2c_stop()
        self._active = []


class BranchBus:
    """Branch segments behind analog switches, seen from the main bus ``bus``."""

    def __init__(self, bus: I2CBus) -> None:
        self.bus = bus
        self.switches: dict[int, MAX4562] = {}
        self._proxies: dict[int, _BranchProxy] = {}
        self.generation = 0  # moves on when a switch or a device is added (who is where)

    def add_switch(self, index: int, switch: MAX4562) -> None:
        """Register switch ``index`` (it is attached to the main bus by the caller, if fitted)."""
        self.switches[index] = switch
        self.generation += 1

    def add_device(self, switch: int, branch: int, addr: int, device: I2CDevice) -> None:
        if switch not in self.switches:
            raise ValueError(f"no analog switch {switch} registered")
        proxy = self._proxies.get(addr)
        if proxy is None:
            proxy = _BranchProxy(self, addr)
            self._proxies[addr] = proxy
            self.bus.attach(addr, proxy)
        proxy.members.append((switch, branch, device))
        proxy._cache.clear()
        self.generation += 1

    def sole_device(self, switch: int, branch: int, addr: int) -> I2CDevice | None:
        """The device at ``addr`` on branch ``branch`` of switch ``switch`` if it is the only one
        there and the branch's proxy is what the main bus has at ``addr``; else None."""
        proxy = self._proxies.get(addr)
        if proxy is None or self.bus.device(addr) is not proxy:
            return None
        found: I2CDevice | None = None
        for sw, br, d in proxy.members:
            if sw == switch and br == branch:
                if found is not None:
                    return None
                found = d
        return found

    def collisions(self, addr: int) -> int:
        proxy = self._proxies.get(addr)
        return proxy.collisions if proxy is not None else 0
