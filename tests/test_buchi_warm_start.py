"""The Buchi solver's warm start: from any set above the winning region, the same answer."""

from __future__ import annotations

import functools

import numpy as np
import pytest

import synthesis.engines.knowledge.game as knowledge_game
from synthesis.engines.games.buchi import solve_buchi_game
from synthesis.engines.knowledge.explore import run_knowledge_game
from synthesis.engines.knowledge.hull import HullGeometry
from synthesis.engines.knowledge.tables import dba_tables
from tests.test_knowledge_hull import paper_system

_paper = functools.cache(paper_system)


def _random_game(rng: np.random.Generator, n: int, n_env: int):
    """Positions own 0-3 environment nodes; each node has 1-3 successor positions."""
    counts = rng.integers(0, 4, n)
    pos_ptr = np.concatenate(([0], np.cumsum(counts)))
    pos_env = rng.integers(0, n_env, int(pos_ptr[-1]))
    sizes = rng.integers(1, 4, n_env)
    env_ptr = np.concatenate(([0], np.cumsum(sizes)))
    env_succ = rng.integers(0, n, int(env_ptr[-1]))
    acc = rng.random(n) < 0.3
    fw = rng.random(n) < 0.1
    fl = ~fw & (rng.random(n) < 0.1)
    cost = rng.integers(0, 5, n)
    return pos_ptr, pos_env, env_ptr, env_succ, acc, fw, fl, cost


def test_warm_start_from_any_superset_gives_the_cold_answer() -> None:
    rng = np.random.default_rng(7)
    lost_some = 0
    for trial in range(300):
        n = int(rng.integers(2, 40))
        game = _random_game(rng, n, int(rng.integers(1, 30)))
        win, choice, cost = solve_buchi_game(*game)
        lost_some += int(not win.all())
        above = win | (rng.random(n) < rng.random())  # the region and some more
        warm = solve_buchi_game(*game, above=above)
        for a, b in zip((win, choice, cost), warm, strict=True):
            np.testing.assert_array_equal(a, b, err_msg=f"trial {trial}")
    assert lost_some > 50  # the games are not all trivially won


def test_warm_start_below_the_region_is_not_the_answer() -> None:
    """The precondition matters: starting from nothing, nothing is won."""
    game = _random_game(np.random.default_rng(3), 30, 20)
    win, _, _ = solve_buchi_game(*game)
    assert win.any()
    below, _, _ = solve_buchi_game(*game, above=np.zeros(30, bool))
    assert not below.any()
    with pytest.raises(ValueError, match="above"):
        solve_buchi_game(*game, above=np.ones(29, bool))


@pytest.mark.parametrize(("layout", "hull"), [("paper3x3_ongrid", False), ("paper3x3", True)])
def test_every_optimistic_solve_of_a_knowledge_game_matches_a_cold_solve(
    monkeypatch: pytest.MonkeyPatch, layout: str, hull: bool
) -> None:
    """Round after round of a real exploration, the warm-started region, strategy and costs
    equal those of a solve from every position."""
    calls = {"warm": 0}

    def checked(*args, above=None):
        got = solve_buchi_game(*args, above=above)
        if above is not None:
            calls["warm"] += 1
            for a, b in zip(solve_buchi_game(*args), got, strict=True):
                np.testing.assert_array_equal(a, b)
        return got

    monkeypatch.setattr(knowledge_game, "solve_buchi_game", checked)
    system, formula = _paper(layout)
    verdict, _, report = run_knowledge_game(
        system,
        dba_tables(formula, system.propositions),
        hull=HullGeometry.of(system) if hull else None,
        heuristic="distance" if hull else "size",
        frontier_weight=1 if hull else 64,
        batch_fraction=0.0 if hull else 0.25,
        max_positions=20_000,
        minimize=False,
    )
    assert calls["warm"] >= 5, report["rounds"]
    assert calls["warm"] == report["rounds"]
    assert verdict is not None or report.get("stopped") == "max_positions"
