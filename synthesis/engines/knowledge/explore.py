"""Exploration of the knowledge game (optimistic / pessimistic rounds) and its entry point."""

from __future__ import annotations

import heapq
import sys
import time

import numpy as np

from synthesis.controller.mealy import MealyMachine
from synthesis.engines.knowledge.game import KnowledgeGame
from synthesis.engines.knowledge.hull import HullGeometry
from synthesis.engines.knowledge.product import KnowledgeProduct
from synthesis.engines.knowledge.tables import TableAutomaton
from synthesis.finite_system import FiniteSystem

CHUNK = 256
"""Positions expanded in one compiled call (:meth:`KnowledgeGame.expand_many`): the heap is
read in chunks of this many, so a chunk's greedy children wait for the next chunk."""


def _explore(
    game: KnowledgeGame,
    deadline: float | None,
    progress: bool,
    max_positions: int | None,
    batch_fraction: float,
    fill: bool = False,
    pessimistic_every: int = 8,
) -> tuple[bool | None, np.ndarray | None, dict[str, object]]:
    rounds = 0
    t0 = time.perf_counter()
    t_solve = 0.0
    t_expand = 0.0

    def info(**kw: object) -> dict[str, object]:
        return {
            "rounds": rounds,
            "solve_seconds": round(t_solve, 3),
            "expand_seconds": round(t_expand, 3),
            **kw,
        }

    while True:
        rounds += 1
        ts = time.perf_counter()
        win_o, choice_o, _, frontier = game.solve(optimistic=True)
        # record the losing knowledges (real: the frontier counted winning)
        game.record_losing(win_o, frontier)
        if not win_o[0]:
            t_solve += time.perf_counter() - ts
            return False, None, info()
        reach = game.strategy_reach(choice_o)
        todo = reach[frontier[reach]].tolist()
        if not todo:
            # the optimistic strategy never leaves the explored part: it is a real win
            t_solve += time.perf_counter() - ts
            return True, choice_o, info()
        if rounds % pessimistic_every == 0:
            win_p, choice_p, _, _ = game.solve(optimistic=False)
            if win_p[0]:
                t_solve += time.perf_counter() - ts
                return True, choice_p, info()
        t_solve += time.perf_counter() - ts
        if deadline is not None and time.perf_counter() > deadline:
            return None, None, info(stopped="timeout")
        if max_positions is not None and game.n_positions > max_positions:
            return None, None, info(stopped="max_positions")
        te = time.perf_counter()
        quota = max(len(todo), int(batch_fraction * game.n_positions), 16)
        size = game.field("size")
        todo.sort(key=lambda p: size[p])
        heap = [(int(size[p]), i, p) for i, p in enumerate(todo)]
        heapq.heapify(heap)
        done = 0
        tick = len(heap)
        while heap and done < quota:
            if deadline is not None and time.perf_counter() > deadline:
                break  # a large batch must not run far past the deadline
            chunk: dict[int, None] = {}
            while heap and len(chunk) < min(CHUNK, quota - done):
                p = heapq.heappop(heap)[2]
                if game.is_open(p):
                    chunk[p] = None
            game.expand_many(chunk)
            done += len(chunk)
            size = game.field("size")
            for c in game.greedy_children_of(list(chunk)).tolist():
                tick += 1
                heapq.heappush(heap, (int(size[c]) + 1, tick, c))
        if done < quota and fill:
            # fill the batch with the smallest-|K| frontier positions that the optimistic
            # winning region reaches (nearest first among equals)
            cand = [p for p in game.good_frontier(win_o).tolist() if game.is_open(p)]
            size = game.field("size")
            cand.sort(key=lambda p: size[p])
            for p in cand[: quota - done]:
                game.expand(p)
                done += 1
        t_expand += time.perf_counter() - te
        if progress:
            print(
                f"[knowledge] round {rounds}: {game.n_positions} positions, "
                f"{done} expanded, strategy frontier {len(todo)}, losing {game.n_losing}, "
                f"max |K| {game.max_knowledge}, {time.perf_counter() - t0:.1f} s",
                file=sys.stderr,
            )


# ---------------------------------------------------------------------------------------------
# Entry points
# ---------------------------------------------------------------------------------------------


def run_knowledge_game(
    system: FiniteSystem,
    aut: TableAutomaton,
    *,
    deadline: float | None = None,
    progress: bool = False,
    max_positions: int | None = None,
    frontier_weight: int = 64,
    batch_fraction: float = 0.25,
    minimize: bool = True,
    fill: bool = False,
    pessimistic_every: int = 8,
    hull: HullGeometry | None = None,
    product: KnowledgeProduct | None = None,
    heuristic: str = "size",
    initial: np.ndarray | None = None,
) -> tuple[bool | None, MealyMachine | None, dict[str, object]]:
    """Explore and solve the knowledge game of ``system`` and the universally read automaton
    ``aut`` (Buchi: accepting transitions infinitely often on every run); with ``hull`` the
    knowledge sets are replaced by their box hulls (:mod:`synthesis.engines.knowledge.hull`:
    a win is real, a loss proves nothing)."""
    t0 = time.perf_counter()
    if product is None:
        product = KnowledgeProduct(system, aut)
    t_product = time.perf_counter() - t0
    game = KnowledgeGame(
        product, frontier_weight=frontier_weight, hull=hull, heuristic=heuristic, initial=initial
    )
    verdict, choice, info = _explore(
        game, deadline, progress, max_positions, batch_fraction, fill, pessimistic_every
    )
    mealy = None
    report: dict[str, object] = {
        "realizable": verdict,
        "knowledge": "hull" if hull is not None else "exact",
        "automaton_states": aut.n_states,
        "product_pairs": int(product.n * product.nq),
        "full_observation_winning_pairs": int(product.win_pair.sum()),
        "positions_explored": int(game.field("expanded").sum()) - 1,
        "positions": game.n_positions - 1,
        "knowledge_sets": game.store.distinct_knowledge(),
        "position_store_mib": round(game.store.nbytes() / 2**20, 1),
        "max_knowledge": game.max_knowledge,
        "losing_knowledges": game.n_losing,
        "product_seconds": round(t_product, 4),
        **info,
    }
    if verdict and choice is not None:
        raw = game.mealy(choice)
        report["controller_states_raw"] = raw.n_states
        reach = game.strategy_reach(choice)
        size = game.field("size")
        report["max_knowledge_strategy"] = int(size[reach[reach > 0]].max(initial=0))
        if minimize:
            from synthesis.controller.minimize import minimize_mealy

            mealy = minimize_mealy(raw)
        else:
            mealy = raw
        report["controller_states"] = mealy.n_states
    return verdict, mealy, report
