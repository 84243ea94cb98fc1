"""The knowledge engine (``--engine knowledge``): the breakpoint game, or the counting game."""

from __future__ import annotations

import sys
import time

import numpy as np

from synthesis.engines.knowledge.explore import run_knowledge_game
from synthesis.engines.knowledge.hull import HullGeometry
from synthesis.engines.knowledge.product import KnowledgeProduct
from synthesis.engines.knowledge.tables import TableAutomaton, dba_tables
from synthesis.engines.result import SynthesisResult
from synthesis.finite_system import FiniteSystem
from synthesis.resources import peak_rss_mib

EXACT_FIRST_POSITIONS = 100_000
"""On a colour sensor whose cells each read one colour, ``knowledge="auto"`` first plays the
exact game up to this many positions (about 4 s): small floors close there (``ABoCD-Tiles-v0``
in 24,761), and larger ones go on with hulls. Measured on random floors outside the benchmark's
seeds (``docs/random_floors.md``): seeds 1001 and 1014 took 26 and 25 s with exact knowledge
alone, 8.2 and 4.7 s with hulls."""


def _auto_settings(
    system: FiniteSystem,
    colour_like: bool,
    knowledge: str,
    heuristic: str,
    batch_fraction: float | None,
) -> tuple[str, str, float]:
    """Resolve ``"auto"``: box hulls, the distance heuristic and strategy-only expansion on a grid
    abstraction with few observations (a colour sensor) where some cell may emit several of them
    (tile edges off the grid: exact knowledge then comes in very many shapes); exact knowledge,
    the size heuristic and speculative batches otherwise (one reading per cell, or a position
    sensor: small knowledge, many observations). With a colour sensor and one reading per cell,
    :func:`solve` moves on to hulls when the exact game does not close within
    :data:`EXACT_FIRST_POSITIONS` positions."""
    ambiguous = bool((np.asarray(system.observations).sum(axis=1) > 1).any())
    if knowledge == "auto":
        knowledge = "hull" if colour_like and ambiguous else "exact"
    if heuristic == "auto":
        heuristic = "distance" if knowledge == "hull" else "size"
    if batch_fraction is None:
        batch_fraction = 0.0 if heuristic == "distance" else 0.25
    return knowledge, heuristic, batch_fraction


def _lookalike_pairs(system: FiniteSystem, k: int = 3) -> list[tuple[int, int]]:
    """Up to ``k`` pairs of initial cells with the same possible observations, as far apart in
    cell index as their group allows (the largest groups first)."""
    groups: dict[bytes, list[int]] = {}
    obs = np.asarray(system.observations, bool)
    for x in np.unique(np.asarray(system.initial, np.int64)).tolist():
        groups.setdefault(obs[x].tobytes(), []).append(x)
    ranked = sorted((g for g in groups.values() if len(g) > 1), key=len, reverse=True)
    return [(g[0], g[-1]) for g in ranked[:k]]


def _refute_from_pairs(
    system: FiniteSystem,
    dba: TableAutomaton,
    product: KnowledgeProduct,
    deadline: float | None,
    progress: bool,
    attempts: list[dict[str, object]],
) -> dict[str, object] | None:
    """The exact game from two look-alike initial cells: fewer runs than from all of ``X^_0``,
    so its loss is the system's loss (knowledge from a subset of the initial cells is a subset
    of the knowledge from all). Each pair gets a slice of the remaining time; the report of the
    first refutation, or ``None``."""
    for pair in _lookalike_pairs(system):
        now = time.perf_counter()
        left = None if deadline is None else deadline - now
        if left is not None and left < 1.0:
            return None
        share = 30.0 if left is None else min(30.0, left / 4)
        verdict, _, report = run_knowledge_game(
            system,
            dba,
            deadline=now + share,
            progress=progress,
            minimize=False,
            product=product,
            initial=np.asarray(pair, np.int64),
        )
        attempts.append(
            {
                "knowledge": "exact",
                "initial_cells": list(pair),
                **{k: report.get(k) for k in ("realizable", "positions", "stopped")},
            }
        )
        if verdict is False:
            report["refuted_from_initial_cells"] = list(pair)
            return report
    return None


def solve(
    system: FiniteSystem,
    formula: str,
    *,
    timeout: float | None = None,
    progress: bool = False,
    max_positions: int | None = None,
    knowledge: str = "auto",
    heuristic: str = "auto",
    frontier_weight: int | None = None,
    batch_fraction: float | None = None,
    minimize: bool = True,
    fill: bool = False,
    pessimistic_every: int = 8,
    **options: object,
) -> SynthesisResult:
    """Synthesize an output-feedback controller with the knowledge-breakpoint game.

    Options: ``knowledge`` (``"exact"``, ``"hull"``: box hulls of the knowledge sets, a sound
    over-approximation, :mod:`synthesis.engines.knowledge.hull`; ``"auto"``), ``heuristic``
    (the cost of an unexplored position in the search: ``"size"``, ``frontier_weight`` per
    pair, or ``"distance"``, the largest full-observation distance to acceptance plus
    ``|K| // frontier_weight``; ``"auto"``), ``max_positions`` (stop undecided beyond this many
    positions), ``batch_fraction`` (extra positions expanded per round, as a fraction of those
    explored), ``minimize``. A hull game that is lost proves nothing, so the exact game is
    then played with the remaining time: the verdict "unrealizable" only ever comes from exact
    knowledge. Tasks with no deterministic Buchi automaton are passed to
    :mod:`synthesis.engines.knowledge.counting` with the remaining options.
    """
    from synthesis.automata.ltl import parse_formula

    t0 = time.perf_counter()
    system.validate()
    parse_formula(formula, system.propositions)
    for name, value, known in (
        ("knowledge", knowledge, ("auto", "exact", "hull")),
        ("heuristic", heuristic, ("auto", "size", "distance")),
    ):
        if value not in known:
            raise ValueError(f"unknown {name} option {value!r}; known: {', '.join(known)}")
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
    grid = HullGeometry.of(system)  # None: no grid abstraction, so no hulls
    colour_like = system.n_observations <= 64 and grid is not None
    # auto on a colour sensor with one reading per cell: exact first, within a position budget
    exact_first = (
        knowledge == "auto"
        and heuristic == "auto"
        and batch_fraction is None
        and frontier_weight is None
        and max_positions is None
        and colour_like
    )
    knowledge, heuristic, batch_fraction = _auto_settings(
        system, colour_like, knowledge, heuristic, batch_fraction
    )
    exact_first = exact_first and knowledge == "exact"
    if frontier_weight is None:
        frontier_weight = 1 if heuristic == "distance" else 64
    geometry = grid if knowledge == "hull" else None
    if knowledge == "hull" and geometry is None:
        raise ValueError("knowledge='hull' needs a grid abstraction (meta['grid_cells'])")
    attempts: list[dict[str, object]] = []
    t_product = time.perf_counter()
    product = KnowledgeProduct(system, dba)
    t_product = time.perf_counter() - t_product
    while True:
        verdict, mealy, report = run_knowledge_game(
            system,
            dba,
            deadline=deadline,
            progress=progress,
            max_positions=EXACT_FIRST_POSITIONS if exact_first else max_positions,
            frontier_weight=frontier_weight,
            batch_fraction=batch_fraction,
            minimize=minimize,
            fill=fill,
            pessimistic_every=pessimistic_every,
            hull=geometry,
            heuristic=heuristic,
            product=product,
        )
        attempts.append(
            {k: report.get(k) for k in ("knowledge", "realizable", "positions", "stopped")}
        )
        if exact_first:
            exact_first = False
            if verdict is None and report.get("stopped") == "max_positions":
                # the exact game did not close within its budget: hulls next (a hull loss then
                # falls back to the exact game with the remaining time, as below)
                if progress:
                    print(
                        f"[knowledge] exact knowledge open after {EXACT_FIRST_POSITIONS:,} "
                        "positions: box hulls next",
                        file=sys.stderr,
                    )
                geometry = grid
                heuristic, frontier_weight, batch_fraction = "distance", 1, 0.0
                continue
            break
        if geometry is None or verdict is not False:
            break
        # the hull game is lost: that proves nothing. A loss is likely, so first try to refute
        # cheaply from two initial cells that look alike, then play the exact game
        if progress:
            print(
                "[knowledge] the hull game is lost (inconclusive): exact knowledge next",
                file=sys.stderr,
            )
        geometry = None
        refuted = _refute_from_pairs(system, dba, product, deadline, progress, attempts)
        if refuted is not None:
            verdict, mealy, report = False, None, refuted
            break
    report["product_seconds"] = round(t_product, 4)
    if len(attempts) > 1:
        report["attempts"] = attempts
    report = {
        "engine": "knowledge",
        "route": "breakpoint",
        "heuristic": heuristic,
        "batch_fraction": batch_fraction,
        **report,
    }
    report["seconds"] = round(time.perf_counter() - t0, 4)
    report["peak_rss_mib"] = round(peak_rss_mib(), 1)
    return SynthesisResult(verdict, mealy, report)
