"""The knowledge game's positions as one flat arena with an open-addressing hash index.

A position's key is ``[|K|, K..., O...]`` (int32, both sets sorted). All keys live back to back
in one int32 arena, ``start[p]`` is where key ``p`` begins (``start[p + 1]`` where it ends), and
a power-of-two hash table maps keys to position ids. Interning a batch of keys is one compiled
call, and a position costs its key plus a few words, instead of two numpy arrays, a bytes key
and a dictionary entry per position.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _hash(a, s, t):
    h = np.uint64(14695981039346656037)
    for i in range(s, t):
        h = (h ^ np.uint64(np.uint32(a[i]))) * np.uint64(1099511628211)
    return h


@njit(cache=True)
def _find(table, mask, arena, start, hashes, data, s, t, h):
    """Slot of the key ``data[s:t]``: holding its position id, or empty (-1)."""
    slot = np.int64(h & np.uint64(mask))
    n = t - s
    while True:
        p = table[slot]
        if p < 0:
            return slot
        if hashes[p] == h and start[p + 1] - start[p] == n:
            a = start[p]
            same = True
            for i in range(n):
                if arena[a + i] != data[s + i]:
                    same = False
                    break
            if same:
                return slot
        slot = (slot + 1) & mask


@njit(cache=True)
def _intern(data, rec_start, arena, n_arena, start, n_pos, table, hashes):
    """Intern every record; capacities are ensured by the caller. Returns (ids, n_arena, n_pos)."""
    n_rec = len(rec_start) - 1
    ids = np.empty(n_rec, np.int64)
    mask = len(table) - 1
    for r in range(n_rec):
        s, t = rec_start[r], rec_start[r + 1]
        h = _hash(data, s, t)
        slot = _find(table, mask, arena, start, hashes, data, s, t, h)
        p = table[slot]
        if p < 0:
            p = n_pos
            for i in range(s, t):
                arena[n_arena] = data[i]
                n_arena += 1
            start[p + 1] = n_arena
            hashes[p] = h
            table[slot] = p
            n_pos += 1
        ids[r] = p
    return ids, n_arena, n_pos


@njit(cache=True)
def _rehash(table, hashes, n_pos):
    mask = len(table) - 1
    for p in range(1, n_pos):
        slot = np.int64(hashes[p] & np.uint64(mask))
        while table[slot] >= 0:
            slot = (slot + 1) & mask
        table[slot] = p


@njit(cache=True)
def _distinct_k(arena, start, n_pos):
    """How many distinct ``K`` parts the positions ``1 .. n_pos - 1`` have."""
    cap = 1
    while cap < 2 * n_pos + 2:
        cap *= 2
    table = np.full(cap, -1, np.int64)
    mask = cap - 1
    n = 0
    for p in range(1, n_pos):
        a = start[p]
        nk = arena[a]
        h = _hash(arena, a, a + 1 + nk)
        slot = np.int64(h & np.uint64(mask))
        while True:
            q = table[slot]
            if q < 0:
                table[slot] = p
                n += 1
                break
            b = start[q]
            if arena[b] == nk:
                same = True
                for i in range(1, nk + 1):
                    if arena[a + i] != arena[b + i]:
                        same = False
                        break
                if same:
                    break
            slot = (slot + 1) & mask
    return n


class PositionStore:
    """Interned keys ``[|K|, K..., O...]``; position 0 is the (keyless) root."""

    def __init__(self) -> None:
        self.arena = np.empty(1 << 16, np.int32)
        self.n_arena = 0
        self.start = np.zeros(1 << 12, np.int64)
        self.hashes = np.zeros(1 << 12, np.uint64)
        self.table = np.full(1 << 13, -1, np.int64)
        self.n = 1  # the root, with an empty key

    def _reserve(self, n_words: int, n_keys: int) -> None:
        if self.n_arena + n_words > len(self.arena):
            new = np.empty(max(2 * len(self.arena), self.n_arena + n_words), np.int32)
            new[: self.n_arena] = self.arena[: self.n_arena]
            self.arena = new
        need = self.n + n_keys + 1
        if need > len(self.start):
            size = max(2 * len(self.start), need)
            start = np.zeros(size, np.int64)
            start[: self.n + 1] = self.start[: self.n + 1]
            hashes = np.zeros(size, np.uint64)
            hashes[: self.n] = self.hashes[: self.n]
            self.start, self.hashes = start, hashes
        if 2 * need > len(self.table):
            size = len(self.table)
            while size < 2 * need:
                size *= 2
            self.table = np.full(size, -1, np.int64)
            _rehash(self.table, self.hashes, self.n)

    def intern(self, data: np.ndarray, rec_start: np.ndarray) -> np.ndarray:
        """Position ids of the keys ``data[rec_start[r]:rec_start[r + 1]]`` (new ones appended)."""
        self._reserve(int(rec_start[-1] - rec_start[0]), len(rec_start) - 1)
        ids, self.n_arena, self.n = _intern(
            np.asarray(data, np.int32),
            np.asarray(rec_start, np.int64),
            self.arena,
            self.n_arena,
            self.start,
            self.n,
            self.table,
            self.hashes,
        )
        return ids

    def key(self, p: int) -> np.ndarray:
        return self.arena[self.start[p] : self.start[p + 1]]

    def knowledge(self, p: int) -> np.ndarray:
        """``K`` of position ``p`` (sorted pairs)."""
        a = int(self.start[p])
        if a == self.start[p + 1]:
            return self.arena[a:a]
        return self.arena[a + 1 : a + 1 + int(self.arena[a])]

    def breakpoint(self, p: int) -> np.ndarray:
        """``O`` of position ``p`` (sorted pairs)."""
        a, b = int(self.start[p]), int(self.start[p + 1])
        if a == b:
            return self.arena[a:a]
        return self.arena[a + 1 + int(self.arena[a]) : b]

    def distinct_knowledge(self) -> int:
        return int(_distinct_k(self.arena, self.start, self.n))

    def nbytes(self) -> int:
        return int(self.n_arena * 4 + self.n * 16 + self.table.nbytes)
