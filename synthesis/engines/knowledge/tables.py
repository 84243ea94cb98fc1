"""A complete automaton read universally, as CSR tables (the knowledge engine's automaton form)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass
class TableAutomaton:
    """A complete automaton read universally, as CSR tables: the transitions of state ``q`` on
    letter ``v`` are ``(tq[j], tacc[j])`` for ``j`` in ``tptr[q * n_letters + v] ..``;
    ``tacc`` marks accepting transitions (a DBA has exactly one transition per letter)."""

    n_states: int
    initial: tuple[int, ...]
    n_letters: int
    tptr: np.ndarray
    tq: np.ndarray
    tacc: np.ndarray

    @classmethod
    def from_rows(cls, n_states, initial, rows) -> TableAutomaton:
        """``rows[q][v]`` = iterable of ``(q2, accepting)``."""
        ptr, tq, ta = [0], [], []
        for q in range(n_states):
            for trans in rows[q]:
                for q2, a in trans:
                    tq.append(int(q2))
                    ta.append(bool(a))
                ptr.append(len(tq))
        n_letters = len(rows[0]) if n_states else 1
        return cls(
            n_states,
            tuple(int(q) for q in initial),
            n_letters,
            np.asarray(ptr, np.int64),
            np.asarray(tq, np.int64),
            np.asarray(ta, bool),
        )


def dba_tables(formula: str, propositions: Sequence[str]) -> TableAutomaton | None:
    from synthesis.automata.translate import deterministic_buchi

    aut = deterministic_buchi(formula, tuple(propositions))
    if aut is None:
        return None
    return TableAutomaton.from_rows(aut.n_states, aut.initial[:1], aut.edges)
