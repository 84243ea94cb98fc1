"""The knowledge-counting safety game, for tasks without a deterministic Buchi automaton.

Persistence and reactivity tasks (``F G p``, ``G F a -> G F b``) have no deterministic Buchi
automaton, so the breakpoint game of :mod:`synthesis.engines.knowledge` does not apply. The
standard Safraless route (Kupferman-Vardi; Schewe-Finkbeiner; Filiot-Jin-Raskin) is used instead:
the universal co-Buchi automaton ``A`` of the task
(``synthesis.automata.translate.universal_cobuchi``, marked transitions rejecting) with a counter
per run of the rejecting transitions seen, capped at ``k``. The automaton states become ``(q, c)``
with ``0 <= c <= k`` plus an overflow sink; every transition into ``(q, c)`` is "accepting" and
every transition into the sink is not. The knowledge game of :mod:`synthesis.engines.knowledge`
over this automaton is then a safety game (no knowledge may contain an overflowed run), explored
and solved by the same code.

A win at bound ``k`` is a real win (every run sees at most ``k`` rejecting transitions, so the
universal co-Buchi automaton accepts). A loss at bound ``k`` proves nothing, so ``k`` is raised
stepwise (``k = k_start, k_start + k_step, ...`` up to ``k_max``); if no bound wins, the verdict
is ``None`` (undecided): only a win is conclusive on this route. The report lists the outcome
per bound.
"""

from __future__ import annotations

import time

from synthesis.engines.knowledge.explore import run_knowledge_game
from synthesis.engines.knowledge.tables import TableAutomaton
from synthesis.engines.result import SynthesisResult
from synthesis.finite_system import FiniteSystem
from synthesis.resources import peak_rss_mib

__all__ = ["solve", "counting_automaton"]


def counting_automaton(formula: str, propositions: tuple[str, ...], k: int) -> TableAutomaton:
    """The universal co-Buchi automaton of ``formula`` with rejecting visits counted up to ``k``
    (Buchi reading: accepting = not overflowed)."""
    from synthesis.automata.translate import universal_cobuchi

    uca = universal_cobuchi(formula, propositions)
    nq = uca.n_states
    width = k + 1
    sink = nq * width
    rows = []
    for q in range(nq):
        for c in range(width):
            row = []
            for v in range(uca.n_letters):
                trans = set()
                for q2, rej in uca.edges[q][v]:
                    c2 = c + (1 if rej else 0)
                    trans.add((sink, False) if c2 > k else (q2 * width + c2, True))
                row.append(sorted(trans))
            rows.append(row)
    rows.append([[(sink, False)] for _ in range(uca.n_letters)])
    return TableAutomaton.from_rows(sink + 1, [q * width for q in uca.initial], rows)


def solve(
    system: FiniteSystem,
    formula: str,
    *,
    timeout: float | None = None,
    progress: bool = False,
    k_start: int = 0,
    k_step: int = 1,
    k_max: int = 16,
    max_positions: int | None = None,
    **options: object,
) -> SynthesisResult:
    """Output-feedback synthesis with the knowledge-counting safety game, ``k`` raised stepwise."""
    t0 = time.perf_counter()
    deadline = None if timeout is None else t0 + timeout
    per_k: list[dict[str, object]] = []
    verdict = None
    mealy = None
    last: dict[str, object] = {}
    k = k_start
    while k <= k_max:
        if deadline is not None and time.perf_counter() > deadline:
            break
        aut = counting_automaton(formula, tuple(system.propositions), k)
        won, m, rep = run_knowledge_game(
            system,
            aut,
            deadline=deadline,
            progress=progress,
            max_positions=max_positions,
            **{k2: options[k2] for k2 in ("frontier_weight", "batch_fraction") if k2 in options},
        )
        per_k.append(
            {
                "k": k,
                "won": won,
                "positions": rep["positions"],
                "max_knowledge": rep["max_knowledge"],
            }
        )
        last = rep
        if progress:
            print(f"[knowledge-counting] k={k}: {won}, {rep['positions']} positions")
        if won:
            verdict, mealy = True, m
            break
        if won is None:  # timeout or position bound inside this k
            break
        k += k_step
    report: dict[str, object] = {
        "engine": "knowledge",
        "route": "counting",
        **last,
        "realizable": verdict,
        "bounds": per_k,
        "k": per_k[-1]["k"] if per_k else None,
        "bound_reached": verdict is None and k > k_max,
        "seconds": round(time.perf_counter() - t0, 4),
        "peak_rss_mib": round(peak_rss_mib(), 1),
    }
    report.setdefault("controller_states", mealy.n_states if mealy is not None else 0)
    return SynthesisResult(verdict, mealy, report)
