"""Expanding knowledge-game positions in one compiled batch builds the same game as one by one."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from synthesis.engines.knowledge.game import KnowledgeGame
from synthesis.engines.knowledge.hull import HullGeometry
from synthesis.engines.knowledge.product import KnowledgeProduct
from synthesis.engines.knowledge.tables import dba_tables
from tests.test_knowledge_hull import paper_system

_paper = functools.cache(paper_system)  # each layout abstracted once for all tests here


def _game(layout: str, hull: bool) -> KnowledgeGame:
    system, formula = _paper(layout)
    product = KnowledgeProduct(system, dba_tables(formula, system.propositions))
    return KnowledgeGame(
        product, hull=HullGeometry.of(system) if hull else None, heuristic="distance"
    )


def _structure(game: KnowledgeGame) -> tuple[list[bytes], list[list[int]], dict[str, list[int]]]:
    """Every position's key, every environment node (input, successors, observations) and
    the per-position fields, in creation order."""
    keys = [game.store.key(p).tobytes() for p in range(game.n_positions)]
    ptr = game.env_ptr.view()
    nodes = [
        [int(game.env_input.view()[e])]
        + game.env_succ.view()[ptr[e] : ptr[e + 1]].tolist()
        + game.env_obs.view()[ptr[e] : ptr[e + 1]].tolist()
        for e in range(len(ptr) - 1)
    ]
    fields = {k: game.field(k).tolist() for k in ("expanded", "dead", "first", "count", "size")}
    return keys, nodes, fields


@pytest.mark.parametrize(
    "layout, hull", [("paper3x3_ongrid", False), ("paper3x3", True), ("paper3x3", False)]
)
def test_batch_expansion_builds_the_same_game(layout: str, hull: bool) -> None:
    one, batch = _game(layout, hull), _game(layout, hull)
    rng = np.random.default_rng(0)
    for _ in range(8):
        # the same chunk of open positions (with a repeat and a closed one) in both games
        open_ = [p for p in range(1, one.n_positions) if one.is_open(p)]
        chunk = rng.permutation(open_)[:300].tolist()
        chunk += chunk[:2] + [0]
        for p in chunk:
            one.expand(p)
        batch.expand_many(chunk)
        assert _structure(one) == _structure(batch)
    assert one.field("expanded").sum() > 1000
    # knowledges proved losing: positions that hold one are left to the antichain check
    open_ = [p for p in range(1, one.n_positions) if one.is_open(p)]
    for p in open_[:: max(1, len(open_) // 20)]:
        losing = one.store.knowledge(p).astype(np.int64)[:2]
        one.add_losing(losing)
        batch.add_losing(losing)
    for p in open_:
        one.expand(p)
    batch.expand_many(open_)
    assert _structure(one) == _structure(batch)
    assert one.field("dead").sum() > 0
