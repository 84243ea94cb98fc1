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

from synthesis.controller.mealy import MealyMachine

__all__ = ["minimize_mealy", "reachable_part", "equivalent"]


def reachable_part(m: MealyMachine) -> MealyMachine:
    """The part of ``m`` reachable from its initial state (renumbered in BFS order)."""
    if m.n_states == 0:
        return m
    order = [m.initial]
    idx = {m.initial: 0}
    i = 0
    while i < len(order):
        z = order[i]
        i += 1
        for z2 in m.next_state[z].tolist():
            if z2 >= 0 and z2 not in idx:
                idx[z2] = len(order)
                order.append(z2)
    old = np.asarray(order, np.int64)
    remap = np.full(m.n_states, -1, np.int64)
    remap[old] = np.arange(len(old))
    nxt = m.next_state[old]
    nxt = np.where(nxt >= 0, remap[np.maximum(nxt, 0)], -1)
    return MealyMachine(len(old), m.n_observations, 0, m.action[old], nxt)


def _coarsest(m: MealyMachine) -> np.ndarray:
    """Block id per state of the coarsest equivalence (``-1`` entries are values)."""
    n = m.n_states
    _, block = np.unique(m.action, axis=0, return_inverse=True)
    block = block.reshape(-1).astype(np.int64)
    n_blocks = int(block.max()) + 1 if n else 0
    while True:
        nb = np.where(m.next_state >= 0, block[np.maximum(m.next_state, 0)], -1)
        sig = np.concatenate([block[:, None], m.action, nb], axis=1)
        _, new = np.unique(sig, axis=0, return_inverse=True)
        new = new.reshape(-1).astype(np.int64)
        k = int(new.max()) + 1 if n else 0
        block = new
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
