"""Independent check of a safety shield (:mod:`synthesis.shield`), sharing none of its code.

The check walks the knowledge sets reachable under the shield, recomputing every knowledge set
from the finite system with its own per-state set arithmetic (Python sets, one state and one
observation at a time), and asserts the inductive invariant that makes the shield sound:

1. every initial knowledge set (the initial states producing observation ``o``) is contained in
   the set the shield starts from, and that set is winning (some input allowed);
2. every reachable stored set is safe: none of its states may satisfy the unsafe proposition;
3. every input the shield allows is enabled in every state of the stored set;
4. for every allowed input and every observation some successor state of the *stored* set can
   produce, the shield's successor entry contains the recomputed successor of the stored set
   (``post(stored, u) & H^-1(o)``) and is winning.

Why a superset is enough. Call a stored set *sound* for a run when it contains the run's exact
knowledge (the states consistent with its observations and inputs). By 1 the first stored set
is sound. If stored ``S`` contains the exact ``K`` then ``post(K, u) & H^-1(o)`` lies in
``post(S, u) & H^-1(o)``, which by 4 lies in the successor entry: soundness is inductive, and
the true state (always in ``K`` for a sound abstraction) is always in the stored set. So by 2
the run never reaches an unsafe state, by 3 no allowed input is ever disabled, and by 4 (and
the observation being one that the true successor produces) the shield always has a next set.
Supersets make the shield more conservative, never more permissive. With ``exact=True`` the
check asks for equality instead (the exact knowledge-set shield).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from synthesis.finite_system import FiniteSystem


@dataclass(frozen=True)
class ShieldCheck:
    """The verdict: ``ok`` and, when not, the first problem found; sets and pairs visited, and
    how many entries held a strict superset of the recomputed knowledge set."""

    ok: bool
    reason: str | None
    reachable_sets: int
    checked_pairs: int
    enlarged: int = 0


def _knowledge_by_observation(system: FiniteSystem, states: set[int]) -> dict[int, frozenset]:
    out: dict[int, set[int]] = {}
    for x in states:
        for o in system.observation_set(x).tolist():
            out.setdefault(int(o), set()).add(x)
    return {o: frozenset(v) for o, v in out.items()}


def check_shield(system: FiniteSystem, shield: object, *, exact: bool = False) -> ShieldCheck:
    """Check ``shield`` (a :class:`synthesis.shield.Shield`) against ``system``; ``exact``:
    every entry must be the recomputed knowledge set itself, not a superset of it."""
    sets = shield.sets
    allowed = shield.allowed
    unsafe = shield.unsafe
    if unsafe not in system.propositions:
        return ShieldCheck(False, f"unknown proposition {unsafe!r}", 0, 0)
    p = system.propositions.index(unsafe)
    seen: set[int] = set()
    todo: deque[int] = deque()
    pairs = 0
    enlarged = 0

    def fail(reason: str) -> ShieldCheck:
        return ShieldCheck(False, reason, len(seen), pairs, enlarged)

    def admit(i: int | None, expect: frozenset, where: str) -> str | None:
        nonlocal enlarged
        if i is None:
            return f"{where}: the shield has no knowledge set for it"
        stored = frozenset(sets[i]) if 0 <= i < len(sets) else frozenset()
        if not expect <= stored or (exact and stored != expect):
            wanted = "" if exact else " nor a superset of it"
            return f"{where}: the shield's knowledge set {i} is not the recomputed one{wanted}"
        enlarged += int(stored != expect)
        if not any(bool(a) for a in allowed[i]):
            return f"{where}: knowledge set {i} allows no input (not winning)"
        if i not in seen:
            seen.add(i)
            todo.append(i)
        return None

    for o, k in _knowledge_by_observation(system, {int(x) for x in system.initial}).items():
        if (err := admit(shield.initial.get(o), k, f"first observation {o}")) is not None:
            return fail(err)
    while todo:
        i = todo.popleft()
        states = frozenset(int(x) for x in sets[i])
        for x in states:
            if not 0 <= x < system.n_states:
                return fail(f"knowledge set {i} names state {x}, which is not in the system")
            if bool(system.pred_may[x, p]):
                return fail(f"knowledge set {i} contains state {x}, which may be {unsafe}")
        for u in range(system.n_inputs):
            if not bool(allowed[i][u]):
                continue
            pairs += 1
            post: set[int] = set()
            for x in states:
                succ = system.successors(x, u)
                if len(succ) == 0:
                    return fail(f"input {u} is allowed in set {i} but disabled in state {x}")
                post.update(int(s) for s in succ)
            for o, k in _knowledge_by_observation(system, post).items():
                nxt = shield.successor.get((i, u, o))
                if (err := admit(nxt, k, f"set {i}, input {u}, observation {o}")) is not None:
                    return fail(err)
    return ShieldCheck(True, None, len(seen), pairs, enlarged)
