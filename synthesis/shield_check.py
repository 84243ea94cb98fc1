"""Independent check of a safety shield (:mod:`synthesis.shield`), sharing none of its code.

The check walks the knowledge sets reachable under the shield, recomputing every knowledge set
from the finite system with its own per-state set arithmetic (Python sets, one state and one
observation at a time), and asserts the inductive invariant that makes the shield sound:

1. every initial knowledge set (the initial states producing observation ``o``) is the one the
   shield starts from, and it is winning (some input allowed);
2. every reachable knowledge set is safe: none of its states may satisfy the unsafe proposition;
3. every input the shield allows is enabled in every state of the set;
4. for every allowed input and every observation some successor state can produce, the
   recomputed successor knowledge set equals the shield's successor entry and is winning.

So every run that follows the shield stays in safe knowledge sets forever, and (by the
abstraction's soundness) the robot never satisfies the unsafe proposition.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

from synthesis.finite_system import FiniteSystem


@dataclass(frozen=True)
class ShieldCheck:
    """The verdict: ``ok`` and, when not, the first problem found; sets and pairs visited."""

    ok: bool
    reason: str | None
    reachable_sets: int
    checked_pairs: int


def _knowledge_by_observation(system: FiniteSystem, states: set[int]) -> dict[int, frozenset]:
    out: dict[int, set[int]] = {}
    for x in states:
        for o in system.observation_set(x).tolist():
            out.setdefault(int(o), set()).add(x)
    return {o: frozenset(v) for o, v in out.items()}


def check_shield(system: FiniteSystem, shield: object) -> ShieldCheck:
    """Check ``shield`` (a :class:`synthesis.shield.Shield`) against ``system``."""
    sets = shield.sets
    allowed = shield.allowed
    unsafe = shield.unsafe
    if unsafe not in system.propositions:
        return ShieldCheck(False, f"unknown proposition {unsafe!r}", 0, 0)
    p = system.propositions.index(unsafe)
    seen: set[int] = set()
    todo: deque[int] = deque()
    pairs = 0

    def fail(reason: str) -> ShieldCheck:
        return ShieldCheck(False, reason, len(seen), pairs)

    def admit(i: int | None, expect: frozenset, where: str) -> str | None:
        if i is None:
            return f"{where}: the shield has no knowledge set for it"
        if not 0 <= i < len(sets) or frozenset(sets[i]) != expect:
            return f"{where}: the shield's knowledge set {i} is not the recomputed one"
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
        states = frozenset(sets[i])
        for x in states:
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
    return ShieldCheck(True, None, len(seen), pairs)
