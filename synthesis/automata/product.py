"""The product UCA of a finite system and the task automaton (Def. 3, ``def:synthUCA``).

Given the abstract system ``S^ = (X^, X^_0, U^, F^, Y^, H^)`` with its predicate map and the
universal co-Buchi automaton ``A_psi`` of the task, the product ``A^`` reads letters
``(y, u)`` (observation, input) and has states ``(x, q)`` plus a rejecting sink ``bot``:

- ``(x, q)`` on ``(y, u)`` with ``y not in H(x)``: no successor (the run dies, it is accepted);
- ``y in H(x)`` and ``F(x, u)`` empty (``u`` not enabled in ``x``): the sink ``bot``;
- ``y in H(x)`` and ``x' in F(x, u)``: every ``(x', q')`` with ``q' in delta(q, v)`` for some
  valuation ``v`` of ``x`` (the automaton reads the valuation of the *current* state ``x``);
- ``bot`` loops on every letter, rejecting.

Rejection is on transitions: ``(x, q) -> (x', q')`` is rejecting when the automaton transition
``q -> q'`` on a valuation of ``x`` is marked (if both a marked and an unmarked one exist, the
marked one is kept: under universal branching it subsumes the other). Only states reachable from
``X^_0 x Q_0`` over all letters are built.

Since the successors of ``(x, q)`` do not depend on ``y`` (beyond ``y in H(x)``), they are
stored once per input: ``succ[s][u]``; ``delta(s, y, u)`` expands Def. 3 on demand.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from synthesis.automata.explicit import ExplicitAutomaton
from synthesis.finite_system import FiniteSystem

__all__ = ["ProductUCA", "product_uca"]

Transition = tuple[int, bool]


@dataclass
class ProductUCA:
    """The reachable part of the product UCA of Def. 3 as plain data.

    - ``states[s] = (x, q)`` for ``s < sink``; ``sink = len(states)`` is ``bot``;
    - ``initial``: the indices of ``X^_0 x Q_0``;
    - ``observations[s]`` (bool, ``n_observations``): ``H^(x)`` (all ``False`` for the sink is
      *not* used: the sink reads every letter);
    - ``succ[s][u]``: the transitions ``(s', rejecting)`` on any ``(y, u)`` with ``y in H(x)``;
      ``((sink, True),)`` when ``u`` is not enabled in ``x``.
    """

    states: list[tuple[int, int]]
    initial: list[int]
    n_observations: int
    n_inputs: int
    observations: np.ndarray
    succ: list[list[tuple[Transition, ...]]]
    automaton_states: int

    @property
    def sink(self) -> int:
        return len(self.states)

    @property
    def n_states(self) -> int:
        """Number of product states including the sink."""
        return len(self.states) + 1

    def delta(self, s: int, y: int, u: int) -> tuple[Transition, ...]:
        """Def. 3: the transitions of state ``s`` on letter ``(y, u)``."""
        if s == self.sink:
            return ((self.sink, True),)
        if not self.observations[s, y]:
            return ()
        return self.succ[s][u]

    def possible(self, s: int, y: int) -> bool:
        """Whether observation ``y`` can occur in state ``s`` (the run lives on)."""
        return s == self.sink or bool(self.observations[s, y])

    @property
    def n_transitions(self) -> int:
        return sum(len(t) for row in self.succ for t in row)


def product_uca(system: FiniteSystem, uca: ExplicitAutomaton) -> ProductUCA:
    """The product UCA of ``system`` and the universal co-Buchi automaton ``uca`` (Def. 3).

    ``uca.propositions`` must name the system's propositions (the letters of both are bitmasks
    over the same tuple); a ``ValueError`` names a mismatch.
    """
    if tuple(uca.propositions) != tuple(system.propositions):
        index = {p: i for i, p in enumerate(system.propositions)}
        missing = [p for p in uca.propositions if p not in index]
        if missing:
            raise ValueError(
                f"the automaton reads proposition(s) {missing} the system does not define"
                f" (system propositions: {system.propositions})"
            )
        perm = [index[p] for p in uca.propositions]
    else:
        perm = None

    def to_letter(v: int) -> int:
        if perm is None:
            return v
        out = 0
        for j, i in enumerate(perm):
            if v >> i & 1:
                out |= 1 << j
        return out

    n_in = system.n_inputs
    val_cache: dict[int, list[int]] = {}

    def valuations(x: int) -> list[int]:
        r = val_cache.get(x)
        if r is None:
            r = sorted({to_letter(v) for v in system.valuations(x)})
            val_cache[x] = r
        return r

    index: dict[tuple[int, int], int] = {}
    states: list[tuple[int, int]] = []

    def intern(key: tuple[int, int]) -> int:
        s = index.get(key)
        if s is None:
            s = len(states)
            index[key] = s
            states.append(key)
        return s

    initial = sorted({intern((int(x), int(q))) for x in system.initial for q in uca.initial})
    ptr = system.succ_ptr
    idx = system.succ_idx
    rows: list[list[list[tuple[tuple[int, int], bool]]]] = []
    frontier = 0
    while frontier < len(states):
        x, q = states[frontier]
        frontier += 1
        # automaton successors of q on the valuations of x (marked wins)
        qnext: dict[int, bool] = {}
        for v in valuations(x):
            for q2, m in uca.edges[q][v]:
                qnext[q2] = qnext.get(q2, False) or bool(m)
        qitems = sorted(qnext.items())
        row: list[list[tuple[tuple[int, int], bool]]] = []
        base = x * n_in
        for u in range(n_in):
            a, b = int(ptr[base + u]), int(ptr[base + u + 1])
            if a == b:
                row.append([])  # not enabled: filled with the sink below
                continue
            ts = [((int(x2), q2), m) for x2 in idx[a:b].tolist() for q2, m in qitems]
            for k, _ in ts:
                intern(k)
            row.append(ts)
        rows.append(row)
    sink = len(states)
    succ: list[list[tuple[Transition, ...]]] = []
    for row in rows:
        srow: list[tuple[Transition, ...]] = []
        for ts in row:
            if not ts:
                srow.append(((sink, True),))
            else:
                srow.append(tuple(sorted((index[k], m) for k, m in ts)))
        succ.append(srow)
    obs = np.asarray(system.observations, dtype=bool)
    observations = obs[[x for x, _ in states]] if states else np.zeros((0, obs.shape[1]), bool)
    return ProductUCA(
        states=states,
        initial=initial,
        n_observations=system.n_observations,
        n_inputs=n_in,
        observations=observations,
        succ=succ,
        automaton_states=uca.n_states,
    )


def reachable_states(prod: ProductUCA) -> Sequence[int]:
    """All product states (the sink included only if some input blocks somewhere)."""
    seen = set(prod.initial)
    stack = list(prod.initial)
    while stack:
        s = stack.pop()
        if s == prod.sink:
            continue
        for ts in prod.succ[s]:
            for s2, _ in ts:
                if s2 not in seen:
                    seen.add(s2)
                    stack.append(s2)
    return sorted(seen)
