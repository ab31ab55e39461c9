"""Seeded, stateless selection: is item `index` hit by a fault of rate `rate` at seed `seed`?

The decision is a pure function of (seed, salt, index), never of time or of what was sent
before, so the same indices are hit on every run, whatever the machine's load (a stalled box
that skips records does not shift the choice of the others). SplitMix64 (Steele, Lea, Flood
2014) as the mixing function: cheap in pure Python and well distributed over consecutive indices.
"""

from __future__ import annotations

import zlib

__all__ = ["salt_of", "unit"]

_M64 = (1 << 64) - 1
_TWO64 = float(1 << 64)


def _mix(x: int) -> int:
    z = (x + 0x9E3779B97F4A7C15) & _M64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _M64
    return z ^ (z >> 31)


def salt_of(name: str) -> int:
    """A stable per-name salt (crc32: Python's str hash changes from process to process)."""
    return zlib.crc32(name.encode("utf-8"))


def unit(seed: int, salt: int, index: int) -> float:
    """A number in [0, 1) that depends only on (seed, salt, index)."""
    return _mix(_mix((seed & _M64) ^ (salt << 32)) ^ (index & _M64)) / _TWO64
