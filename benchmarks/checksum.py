"""Undetected 2-bit errors per frame type, protocol version 1 (popcount) and 2 (CRC-8), side by side.

Every pair of bit positions in each frame type's example frame (protocol/examples.py) is
flipped and handed to the frame's receiver check (``passes_check``: the module's rules 1-2
for a request, the host's framing and CHK test for a response). The figure is the fraction
of all 2-bit errors that still pass: an undetected corruption. A popcount's misses depend on
how many 1 bits a frame holds, so response DATA is random (seeded, SAMPLES frames per type),
as measured values are; requests carry valid fields (mostly zeros: what a stopped robot sends).

Version 2 is not at 0: a request turned into a popcount-valid IDENTIFY passes (the discovery
rule; harmless, IDENTIFY changes nothing), and an error in LEN makes the receiver check a
shorter frame, where the CRC has no length guarantee (1/256).

A second table lists, per version 2 response, the 2-bit errors CRC-8 passes on the wire and
how many of them the host's frame structure and its confirm read catch (none is left).

Usage: python benchmarks/checksum.py
"""

from __future__ import annotations

import itertools
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

import protocol  # noqa: E402
from protocol.examples import FrameType, frame_types, passes_check  # noqa: E402

SAMPLES = 4


def undetected_2bit(version: int, ft: FrameType) -> tuple[int, int]:
    """(2-bit errors that pass, all 2-bit errors) of one frame type."""
    frame = ft.frame
    n = len(frame) * 8
    passed = total = 0
    for a, b in itertools.combinations(range(n), 2):
        raw = bytearray(frame)
        raw[a // 8] ^= 0x80 >> (a % 8)
        raw[b // 8] ^= 0x80 >> (b % 8)
        total += 1
        passed += passes_check(version, ft, bytes(raw))
    return passed, total


def samples(version: int, ft: FrameType, rng: np.random.Generator) -> list[FrameType]:
    """``ft`` itself for a request; SAMPLES frames with random DATA for a response."""
    if ft.request or ft.frame[1] == 0:
        return [ft]
    check = protocol.framing(version, protocol.MODULE_ADDRESS[ft.module]).response
    return [ft._replace(frame=protocol.encode_frame(ft.frame[0], rng.bytes(ft.frame[1]), check))
            for _ in range(SAMPLES)]


def fraction(version: int, ft: FrameType, seed: int) -> tuple[int, int]:
    passed = total = 0
    for s in samples(version, ft, np.random.default_rng(seed)):
        p, t = undetected_2bit(version, s)
        passed += p
        total += t
    return passed, total


def main() -> None:
    v1, v2 = frame_types(1), frame_types(2)
    print(f"{'frame type':36} {'bytes':>5} {'2-bit errors':>12} {'v1 undetected':>14} {'v2 undetected':>14}")
    sums = [0, 0, 0]
    for i, (f1, f2) in enumerate(zip(v1, v2, strict=True)):
        p1, total = fraction(1, f1, i)
        p2, _ = fraction(2, f2, i)  # the same DATA as version 1's (same seed)
        sums[0] += p1
        sums[1] += p2
        sums[2] += total
        print(f"{f1.label:36} {len(f1.frame):5} {total:12} {p1 / total:13.1%} {p2 / total:13.2%}")
        sys.stdout.flush()
    print(f"{'all frame types':36} {'':5} {sums[2]:12} {sums[0] / sums[2]:13.1%} {sums[1] / sums[2]:13.2%}")
    print()
    blind_table()


def blind_table() -> None:
    """The v2 responses' 2-bit errors that pass the CRC on the wire, and what catches them
    (host/link/crc_blind.py; docs/protocol.md "Defence in depth")."""
    from host.link.crc_blind import CONFIRM, STRUCTURE, blind_pairs, confirm_prefix_len

    print(f"{'v2 response':16} {'CRC-blind pairs':>15} {'structure':>9} {'confirm read':>12} "
          f"{'prefix bytes':>12} {'left':>4}")
    for c in protocol.COMMANDS:
        pairs = blind_pairs(c.name)
        if not pairs:
            continue
        n = confirm_prefix_len(c.name)
        by_structure = sum(p.caught_by == STRUCTURE for p in pairs)
        by_confirm = sum(p.caught_by == CONFIRM and p.bits[0] < 8 * n for p in pairs)
        print(f"{c.name:16} {len(pairs):15} {by_structure:9} {by_confirm:12} {n:12} "
              f"{len(pairs) - by_structure - by_confirm:4}")


if __name__ == "__main__":
    main()
