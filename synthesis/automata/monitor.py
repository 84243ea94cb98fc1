"""A reward machine: the task's deterministic Buchi automaton as arrays (environments' reward)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from synthesis.automata.errors import FormulaError
from synthesis.automata.explicit import AutomatonError, ExplicitAutomaton, letter_of
from synthesis.automata.scc import strongly_connected_components

if TYPE_CHECKING:  # Spot is needed only to translate a formula, not to run a monitor
    import spot


class Monitor:
    """A reward machine: a deterministic complete Buchi automaton as arrays.

    - ``next_state`` (int, ``n_states x n_letters``) and ``accepting`` (bool, same shape: the
      transition is accepting);
    - ``violating`` (bool, ``n_states``): no accepting transition can be taken infinitely often
      any more, i.e. the task is violated on every continuation;
    - ``distance`` (float, ``n_states``): the least number of letters until an accepting
      transition whose target is not violating is taken (counting the letter of that
      transition, so it is ``>= 1``); ``inf`` for violating states.
    """

    def __init__(self, automaton: ExplicitAutomaton) -> None:
        if not (automaton.deterministic and automaton.complete and len(automaton.initial) == 1):
            raise AutomatonError("a monitor needs a deterministic complete automaton")
        self.automaton = automaton
        self.propositions = automaton.propositions
        self.initial = int(automaton.initial[0])
        self.n_states = automaton.n_states
        self.n_letters = automaton.n_letters
        ns, nl = self.n_states, self.n_letters
        table = np.asarray(automaton.edges, dtype=np.int64).reshape(ns, nl, 2)
        self.next_state = np.ascontiguousarray(table[:, :, 0])
        self.accepting = table[:, :, 1].astype(bool)
        adj = [sorted(set(self.next_state[q].tolist())) for q in range(ns)]
        comp = strongly_connected_components(ns, adj)
        # An accepting transition inside an SCC lies on a cycle.
        good = self.accepting & (comp[self.next_state] == comp[:, None])
        alive = good.any(axis=1)
        # Backward reachability to the sources of good transitions.
        pred: list[list[int]] = [[] for _ in range(ns)]
        for q in range(ns):
            for q2 in adj[q]:
                pred[q2].append(q)
        frontier = np.flatnonzero(alive).tolist()
        while frontier:
            v = frontier.pop()
            for u in pred[v]:
                if not alive[u]:
                    alive[u] = True
                    frontier.append(u)
        self.violating = ~alive
        target = self.accepting & alive[self.next_state]
        dist = np.full(ns, np.inf)
        for _ in range(ns + 1):
            cand = np.where(target, 1.0, 1.0 + dist[self.next_state])
            new = cand.min(axis=1) if nl else dist
            new[self.violating] = np.inf
            if np.array_equal(new, dist):
                break
            dist = new
        self.distance = dist

    def step(self, state: int, letter: int) -> tuple[int, bool]:
        """``(next state, whether the transition taken is accepting)``."""
        return int(self.next_state[state, letter]), bool(self.accepting[state, letter])

    def letter(self, true_props: Iterable[str]) -> int:
        """The bitmask of the set of true propositions ``true_props``."""
        return letter_of(self.propositions, true_props)

    def __repr__(self) -> str:
        return (
            f"Monitor(n_states={self.n_states}, propositions={self.propositions}, "
            f"initial={self.initial})"
        )


def monitor(formula: str | spot.formula, propositions: Sequence[str] | None = None) -> Monitor:
    """The reward machine of ``formula`` (``FormulaError`` if it has no deterministic Buchi
    automaton, i.e. is not a recurrence property). Needs Spot (translation)."""
    from synthesis.automata.translate import deterministic_buchi

    aut = deterministic_buchi(formula, propositions)
    if aut is None:
        raise FormulaError(
            f"formula {str(formula)!r} has no deterministic Buchi automaton (it is not a "
            "recurrence property, e.g. it contains F G), so it cannot be used as a monitor"
        )
    return Monitor(aut)
