"""Minimisation of Mealy controllers by partition refinement.

Two memory states are merged when they are equivalent: on every observation they output the
same input (``-1``, undefined, counts as a value of its own) and move to equivalent states.
The coarsest such partition is computed by Moore-style refinement (split blocks by the
signature ``(action row, block of next state row)`` until stable); states unreachable from
the initial one are dropped first. Treating ``-1`` as a value keeps the closed loop exactly the
same (the minimal machine is bisimilar to the input), so a certified controller stays certified.

Exploiting the undefined entries as don't-cares (incompletely specified machines) can merge
more, but a minimum closed cover is NP-hard; :func:`minimize_mealy` with ``dont_care=True``
adds a greedy, *checked* merge: compatible states (same defined outputs, compatible successors,
as a greatest fixpoint) are merged in classes only when the classes are closed under successors;
the result is a machine that agrees with the input on every entry the input defines.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from synthesis.controller.mealy import MealyMachine

__all__ = ["minimize_mealy", "reachable_part", "equivalent"]


@njit(cache=True)
def _bfs(nxt, initial):
    n, m = nxt.shape
    idx = np.full(n, -1, np.int64)
    order = np.empty(n, np.int64)
    order[0] = initial
    idx[initial] = 0
    k = 1
    i = 0
    while i < k:
        z = order[i]
        i += 1
        for y in range(m):
            z2 = nxt[z, y]
            if z2 >= 0 and idx[z2] < 0:
                idx[z2] = k
                order[k] = z2
                k += 1
    return order[:k], idx


def reachable_part(m: MealyMachine) -> MealyMachine:
    """The part of ``m`` reachable from its initial state (renumbered in BFS order)."""
    if m.n_states == 0:
        return m
    old, remap = _bfs(np.ascontiguousarray(m.next_state, np.int64), int(m.initial))
    if len(old) == m.n_states and m.initial == 0 and np.array_equal(old, np.arange(len(old))):
        return m  # already reachable and in BFS order: no copy
    nxt = m.next_state[old]
    nxt = np.where(nxt >= 0, remap[np.maximum(nxt, 0)], -1)
    return MealyMachine(len(old), m.n_observations, 0, m.action[old], nxt)


@njit(cache=True)
def _refine(action, nxt, block):
    """One Moore refinement step: new block ids by the signature ``(block, action row, block of
    next-state row)``, hashed and then compared entry by entry (no hash collision can merge)."""
    n, m = action.shape
    h = np.empty(n, np.uint64)
    for z in range(n):
        v = np.uint64(14695981039346656037)
        v = (v ^ np.uint64(block[z] + 1)) * np.uint64(1099511628211)
        for y in range(m):
            a = action[z, y]
            b = block[nxt[z, y]] if nxt[z, y] >= 0 else -1
            if a < 0 and b < 0:
                continue
            v = (v ^ np.uint64(y + 1)) * np.uint64(1099511628211)
            v = (v ^ np.uint64(a + 2)) * np.uint64(1099511628211)
            v = (v ^ np.uint64(b + 2)) * np.uint64(1099511628211)
        h[z] = v
    order = np.argsort(h, kind="mergesort")
    new = np.full(n, -1, np.int64)
    reps = np.empty(n, np.int64)
    k = 0
    i = 0
    while i < n:
        j = i
        while j < n and h[order[j]] == h[order[i]]:
            j += 1
        r0 = k  # representatives of this hash run: reps[r0:k]
        for t in range(i, j):
            z = order[t]
            found = -1
            for r in range(r0, k):
                w = reps[r]
                same = block[w] == block[z]
                y = 0
                while same and y < m:
                    bz = block[nxt[z, y]] if nxt[z, y] >= 0 else -1
                    bw = block[nxt[w, y]] if nxt[w, y] >= 0 else -1
                    same = action[z, y] == action[w, y] and bz == bw
                    y += 1
                if same:
                    found = r
                    break
            if found < 0:
                reps[k] = z
                found = k
                k += 1
            new[z] = found
        i = j
    return new, k


def _coarsest(m: MealyMachine) -> np.ndarray:
    """Block id per state of the coarsest equivalence (``-1`` entries are values)."""
    n = m.n_states
    if n == 0:
        return np.zeros(0, np.int64)
    action = np.ascontiguousarray(m.action, np.int64)
    nxt = np.ascontiguousarray(m.next_state, np.int64)
    block = np.zeros(n, np.int64)
    n_blocks = 1
    while True:
        block, k = _refine(action, nxt, block)
        if k == n_blocks:
            return block
        n_blocks = k


def _quotient(m: MealyMachine, block: np.ndarray) -> MealyMachine:
    k = int(block.max()) + 1
    rep = np.full(k, -1, np.int64)
    # a representative per block; for don't-care merges take the defined entries of any member
    action = np.full((k, m.n_observations), -1, np.int64)
    nxt = np.full((k, m.n_observations), -1, np.int64)
    for z in range(m.n_states):
        b = block[z]
        if rep[b] < 0:
            rep[b] = z
        row_a = m.action[z]
        row_n = m.next_state[z]
        defined = row_a >= 0
        action[b, defined] = row_a[defined]
        nxt[b, defined] = block[row_n[defined]]
    out = MealyMachine(k, m.n_observations, int(block[m.initial]), action, nxt)
    return reachable_part(out)


def _dont_care_blocks(m: MealyMachine) -> np.ndarray | None:
    """A greedy closed partition into pairwise-compatible classes, or ``None``."""
    n = m.n_states
    if n > 4000:
        return None
    a, s = m.action, m.next_state
    both = (a[:, None, :] >= 0) & (a[None, :, :] >= 0)
    comp = ~np.any(both & (a[:, None, :] != a[None, :, :]), axis=2)
    while True:
        ok = comp.copy()
        for y in range(m.n_observations):
            sy = s[:, y]
            d = sy >= 0
            idx = np.flatnonzero(d)
            if len(idx) == 0:
                continue
            sub = comp[np.ix_(sy[idx], sy[idx])]
            ok[np.ix_(idx, idx)] &= sub
        if np.array_equal(ok, comp):
            break
        comp = ok
    block = np.full(n, -1, np.int64)
    k = 0
    for z in range(n):
        if block[z] >= 0:
            continue
        members = [z]
        block[z] = k
        for z2 in range(z + 1, n):
            if block[z2] < 0 and all(comp[z2, w] for w in members):
                members.append(z2)
                block[z2] = k
        k += 1
    # closure: all members' successors on each observation must fall in one block
    for y in range(m.n_observations):
        sy = s[:, y]
        for b in range(k):
            members = np.flatnonzero((block == b) & (sy >= 0))
            if len(members) and len(np.unique(block[sy[members]])) > 1:
                return None
    return block


def minimize_mealy(m: MealyMachine, *, dont_care: bool = False) -> MealyMachine:
    """The minimal machine equivalent to ``m`` (see the module docstring)."""
    m = reachable_part(m)
    if m.n_states <= 1:
        return m
    q = _quotient(m, _coarsest(m))
    if dont_care:
        block = _dont_care_blocks(q)
        if block is not None and int(block.max()) + 1 < q.n_states:
            q2 = _quotient(q, block)
            q = _quotient(q2, _coarsest(q2))
    return q


def equivalent(m1: MealyMachine, m2: MealyMachine) -> bool:
    """Do ``m1`` and ``m2`` produce the same input on every observation sequence (with ``-1``
    as a value)? Checked on the product of their reachable parts."""
    if m1.n_observations != m2.n_observations:
        return False
    seen = {(m1.initial, m2.initial)}
    stack = [(m1.initial, m2.initial)]
    while stack:
        z1, z2 = stack.pop()
        if not np.array_equal(m1.action[z1], m2.action[z2]):
            return False
        for y in range(m1.n_observations):
            a, b = int(m1.next_state[z1, y]), int(m2.next_state[z2, y])
            if (a < 0) != (b < 0):
                return False
            if a >= 0 and (a, b) not in seen:
                seen.add((a, b))
                stack.append((a, b))
    return True
