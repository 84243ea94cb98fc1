"""The knowledge engine (``--engine knowledge``): the breakpoint game, or the counting game."""

from __future__ import annotations

import time

from synthesis.engines.knowledge.explore import run_knowledge_game
from synthesis.engines.knowledge.tables import dba_tables
from synthesis.engines.result import SynthesisResult
from synthesis.finite_system import FiniteSystem
from synthesis.resources import peak_rss_mib


def solve(
    system: FiniteSystem,
    formula: str,
    *,
    timeout: float | None = None,
    progress: bool = False,
    max_positions: int | None = None,
    frontier_weight: int = 64,
    batch_fraction: float = 0.25,
    minimize: bool = True,
    fill: bool = False,
    pessimistic_every: int = 8,
    **options: object,
) -> SynthesisResult:
    """Synthesize an output-feedback controller with the knowledge-breakpoint game.

    Options: ``max_positions`` (stop undecided beyond this many positions), ``frontier_weight``
    (cost per pair of an unexplored position in the search heuristic), ``batch_fraction``
    (positions expanded per round, as a fraction of those explored), ``minimize``. Tasks with no
    deterministic Buchi automaton are passed to :mod:`synthesis.engines.knowledge.counting` with the
    remaining options.
    """
    from synthesis.automata.ltl import parse_formula

    t0 = time.perf_counter()
    system.validate()
    parse_formula(formula, system.propositions)
    dba = dba_tables(formula, system.propositions)
    if dba is None:
        from synthesis.engines.knowledge.counting import solve as solve_counting

        res = solve_counting(system, formula, timeout=timeout, progress=progress, **options)
        res.report["engine"] = "knowledge"
        res.report["route"] = (
            "counting: the task has no deterministic Buchi automaton (Manna-Pnueli class above "
            "recurrence), so the knowledge-counting safety game with k raised stepwise is used"
        )
        return res
    deadline = None if timeout is None else t0 + timeout
    verdict, mealy, report = run_knowledge_game(
        system,
        dba,
        deadline=deadline,
        progress=progress,
        max_positions=max_positions,
        frontier_weight=frontier_weight,
        batch_fraction=batch_fraction,
        minimize=minimize,
        fill=fill,
        pessimistic_every=pessimistic_every,
    )
    report = {"engine": "knowledge", "route": "breakpoint", **report}
    report["seconds"] = round(time.perf_counter() - t0, 4)
    report["peak_rss_mib"] = round(peak_rss_mib(), 1)
    return SynthesisResult(verdict, mealy, report)
