"""Cube covers over the action bits (transitions that share a target, merged over the actions)."""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

Cube = tuple[int, int]  # (mask, value): the bits in mask equal value


@lru_cache(maxsize=65536)
def cube_cover(on: frozenset[int], dc: frozenset[int], nbits: int) -> tuple[Cube, ...]:
    """A small set of cubes whose union contains ``on`` and lies within ``on | dc``
    (prime implicants by merging, then a greedy cover)."""
    if not on:
        return ()
    full = (1 << nbits) - 1
    allowed = on | dc
    if len(allowed) == 1 << nbits:
        return ((0, 0),)
    level = {(full, v) for v in allowed}
    primes: set[Cube] = set()
    while level:
        nxt: set[Cube] = set()
        merged: set[Cube] = set()
        for mask, val in level:
            for i in range(nbits):
                b = 1 << i
                if mask & b and not val & b:
                    other = (mask, val | b)
                    if other in level:
                        nxt.add((mask & ~b, val))
                        merged.add((mask, val))
                        merged.add(other)
        primes |= level - merged
        level = nxt

    def covers(c: Cube, v: int) -> bool:
        return v & c[0] == c[1]

    todo = set(on)
    chosen: list[Cube] = []
    plist = sorted(primes, key=lambda c: (bin(c[0]).count("1"), c))
    while todo:
        best = max(plist, key=lambda c: sum(1 for v in todo if covers(c, v)))
        chosen.append(best)
        todo = {v for v in todo if not covers(best, v)}
    return tuple(chosen)


def neg_cube(bits: Sequence[int], cube: Cube) -> list[int]:
    """Literals that are all false exactly when the action bits equal the cube."""
    mask, val = cube
    return [(-bits[i] if val >> i & 1 else bits[i]) for i in range(len(bits)) if mask >> i & 1]


# ---------------------------------------------------------------------------------------------
# The n-independent preparation
# ---------------------------------------------------------------------------------------------
