"""Automata with explicitly enumerated letters, and lasso acceptance.

A letter is an int bitmask over a tuple of propositions (bit ``i`` = ``propositions[i]`` is
true). An :class:`ExplicitAutomaton` lists, for every state and letter, the transitions
``(q', marked)``; it is read existentially (Buchi) or universally (co-Buchi, marked =
rejecting) as its ``kind`` says. Built with Spot by :mod:`synthesis.automata.translate`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from synthesis.automata.errors import FormulaError
from synthesis.automata.scc import strongly_connected_components

#: Letters are enumerated explicitly; beyond this many propositions that is unreasonable.
MAX_PROPOSITIONS = 16


class AutomatonError(ValueError):
    """Malformed or unsupported automaton (HOA text, acceptance condition, propositions)."""


@dataclass
class ExplicitAutomaton:
    """An omega-automaton with letters enumerated explicitly.

    A letter is an int bitmask over ``propositions`` (bit ``i`` = ``propositions[i]`` is true);
    ``propositions`` may be a superset of the formula's propositions (extra ones are don't-cares).
    ``edges[q][letter]`` is the tuple of all transitions ``(q_next, marked)`` of ``q`` on
    ``letter``; ``marked`` = the transition is in the acceptance set (accepting for a Buchi
    reading, rejecting for a universal co-Buchi reading). ``kind`` is ``"buchi"`` (read
    existentially or universally as the user decides) or ``"dba"`` (deterministic Buchi).
    """

    propositions: tuple[str, ...]
    n_states: int
    initial: tuple[int, ...]
    edges: list[list[tuple[tuple[int, bool], ...]]]
    kind: str
    deterministic: bool
    complete: bool

    def __post_init__(self) -> None:
        self.propositions = tuple(self.propositions)
        self.initial = tuple(int(q) for q in self.initial)
        if self.kind not in ("buchi", "dba"):
            raise AutomatonError(
                f"unknown automaton kind {self.kind!r} (expected 'buchi' or 'dba')"
            )
        if len(set(self.propositions)) != len(self.propositions):
            raise AutomatonError(f"duplicate propositions in {self.propositions}")
        if len(self.edges) != self.n_states:
            raise AutomatonError(
                f"edges has {len(self.edges)} rows but the automaton has {self.n_states} states"
            )
        for q in self.initial:
            if not 0 <= q < self.n_states:
                raise AutomatonError(f"initial state {q} out of range 0..{self.n_states - 1}")
        n_letters = self.n_letters
        for q, row in enumerate(self.edges):
            if len(row) != n_letters:
                raise AutomatonError(
                    f"state {q} has transitions for {len(row)} letters, expected {n_letters}"
                )

    @property
    def n_letters(self) -> int:
        return 1 << len(self.propositions)

    def successors(self, q: int, letter: int) -> tuple[tuple[int, bool], ...]:
        """All transitions ``(q_next, marked)`` of state ``q`` on ``letter``."""
        return self.edges[q][letter]

    def letter(self, true_props: Iterable[str]) -> int:
        """The bitmask of the set ``true_props`` (``FormulaError`` on unknown names)."""
        return letter_of(self.propositions, true_props)

    def letter_props(self, letter: int) -> frozenset[str]:
        """The set of propositions true in ``letter``."""
        return frozenset(p for i, p in enumerate(self.propositions) if letter >> i & 1)

    @property
    def n_transitions(self) -> int:
        return sum(len(t) for row in self.edges for t in row)


def letter_of(propositions: Sequence[str], true_props: Iterable[str]) -> int:
    if isinstance(true_props, str):
        true_props = [true_props]
    index = {p: i for i, p in enumerate(propositions)}
    out = 0
    for p in true_props:
        if p not in index:
            raise FormulaError(
                f"unknown proposition {p!r}; known: {', '.join(propositions) or '(none)'}"
            )
        out |= 1 << index[p]
    return out


def accepts_lasso(
    aut: ExplicitAutomaton,
    prefix_letters: Sequence[int],
    cycle_letters: Sequence[int],
    universal: bool = False,
) -> bool:
    """Whether ``aut`` accepts the lasso word ``prefix . cycle^omega`` (letters as bitmasks).

    ``universal=False``: Buchi reading (some run visits marked transitions infinitely often).
    ``universal=True``: universal co-Buchi reading (every run visits marked transitions only
    finitely often) -- the complement of the Buchi reading on the same structure.
    """
    if len(cycle_letters) == 0:
        raise ValueError("the cycle of a lasso word must not be empty")
    word = [int(x) for x in prefix_letters] + [int(x) for x in cycle_letters]
    for x in word:
        if not 0 <= x < aut.n_letters:
            raise ValueError(f"letter {x} out of range 0..{aut.n_letters - 1}")
    n_pos = len(word)
    loop = len(prefix_letters)
    ns = aut.n_states

    def node(pos: int, q: int) -> int:
        return pos * ns + q

    # Reachable part of the product (lasso position x state).
    adj: dict[int, list[tuple[int, bool]]] = {}
    frontier = [node(0, q) for q in aut.initial]
    seen = set(frontier)
    while frontier:
        v = frontier.pop()
        pos, q = divmod(v, ns)
        npos = pos + 1 if pos + 1 < n_pos else loop
        out = [(node(npos, q2), m) for q2, m in aut.successors(q, word[pos])]
        adj[v] = out
        for w, _ in out:
            if w not in seen:
                seen.add(w)
                frontier.append(w)
    nodes = sorted(seen)
    idx = {v: i for i, v in enumerate(nodes)}
    small_adj = [[idx[w] for w, _ in adj[v]] for v in nodes]
    comp = strongly_connected_components(len(nodes), small_adj)
    buchi_accepts = any(m and comp[idx[v]] == comp[idx[w]] for v in nodes for w, m in adj[v])
    return (not buchi_accepts) if universal else buchi_accepts
