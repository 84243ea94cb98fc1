"""Box hulls of knowledge sets, the position store and the engine's hull mode."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from synthesis.certificate import certify
from synthesis.engines.knowledge.hull import HullGeometry, hull_pairs
from synthesis.engines.knowledge.product import KnowledgeProduct
from synthesis.engines.knowledge.solve import solve
from synthesis.engines.knowledge.store import PositionStore
from synthesis.engines.knowledge.tables import dba_tables
from synthesis.examples.grid_robot import DEFAULT_TASK, grid_robot_system
from synthesis.finite_system import FiniteSystem
from tests.test_knowledge import reference_verdict


def _with_grid(system: FiniteSystem, n: int, headings: int) -> FiniteSystem:
    """The toy robot's cells are ``(j * n + i) * nh + h``: a grid of shape (nh, n, m) with the
    heading (dimension 0) fastest and periodic."""
    nh = max(headings, 1)
    system.meta = {
        **system.meta,
        "grid_cells": (nh, n, system.n_states // (nh * n)),
        "grid_periodic": (0,),
    }
    return system


def _hull(pr: KnowledgeProduct, geo: HullGeometry, k: np.ndarray, y: int) -> np.ndarray:
    out = np.empty(pr.n * pr.nq, np.int64)
    w = hull_pairs(
        np.sort(k).astype(np.int64),
        pr.n,
        pr.nq,
        y,
        geo.coords,
        geo.box_strides,
        geo.box_shape,
        geo.snap,
        geo.offset,
        geo.group,
        geo.n_groups,
        pr.win_pair,
        pr.obs,
        np.zeros(0, bool),
        out,
    )
    return out[:w].copy()


@pytest.mark.parametrize("seed", range(4))
def test_hull_contains_the_knowledge_and_only_admissible_pairs(seed):
    n = 7
    system = _with_grid(
        grid_robot_system(
            n, headings=4, seed=seed, ambiguous=0.5, pickup=[(0, 0)], dropoff=[(6, 6)]
        ),
        n,
        4,
    )
    pr = KnowledgeProduct(system, dba_tables(DEFAULT_TASK, system.propositions))
    geo = HullGeometry.of(system)
    rng = np.random.default_rng(seed)
    nq = pr.nq
    good = np.flatnonzero(pr.win_pair)
    for _ in range(200):
        y = int(rng.integers(system.n_observations))
        cand = good[pr.obs[good // nq, y]]
        if len(cand) == 0:
            continue
        k = rng.choice(cand, size=min(len(cand), int(rng.integers(1, 6))), replace=False)
        h = _hull(pr, geo, k, y)
        assert set(k.tolist()) <= set(h.tolist())
        assert np.all(np.diff(h) > 0)  # sorted, no duplicates
        assert pr.win_pair[h].all() and pr.obs[h // nq, y].all()
        # every hull pair lies in the box of its (heading, q) group
        cells_k, cells_h = k // nq, h // nq
        for e, x in zip(h.tolist(), cells_h.tolist(), strict=True):
            same = [
                kk
                for kk, xk in zip(k.tolist(), cells_k.tolist(), strict=True)
                if kk % nq == e % nq and geo.group[xk] == geo.group[x]
            ]
            c = geo.coords[[kk // nq for kk in same]]
            assert (c.min(axis=0) <= geo.coords[x]).all() and (geo.coords[x] <= c.max(axis=0)).all()


SMALL = [
    dict(n=4, seed=s, headings=0, ambiguous=a, start=st)
    for s, a, st in itertools.product(range(3), (0.0, 0.6), ([(2, 2)], [(1, 2), (2, 2)]))
] + [dict(n=3, seed=s, headings=4, ambiguous=0.6, start=[(1, 1)]) for s in range(3)]


@pytest.mark.parametrize("kw", SMALL, ids=lambda kw: "-".join(f"{k}{v}" for k, v in kw.items()))
def test_hull_mode_agrees_with_brute_force_and_is_certified(kw):
    kw = dict(kw)
    n = kw.pop("n")
    system = _with_grid(
        grid_robot_system(
            n, pickup=[(0, 0)], dropoff=[(n - 1, n - 1)], density=0.9, colours=3, **kw
        ),
        n,
        kw["headings"],
    )
    res = solve(system, DEFAULT_TASK, knowledge="hull")
    assert res.realizable is reference_verdict(system, DEFAULT_TASK)
    first = res.report.get("attempts", [res.report])[0]
    assert first["knowledge"] == "hull"
    if res.realizable:
        assert certify(system, res.mealy, DEFAULT_TASK).ok
    else:
        # a lost hull game proves nothing: the "unrealizable" verdict comes from exact knowledge,
        # from all initial cells or from two look-alike ones (fewer runs: a loss there is real)
        assert res.report["knowledge"] == "exact"
        assert [a["knowledge"] for a in res.report["attempts"]][:2] == ["hull", "exact"]
        pair = res.report.get("refuted_from_initial_cells")
        if pair is not None:
            assert set(pair) <= set(system.initial.tolist())
            assert (system.observations[pair[0]] == system.observations[pair[1]]).all()


def test_lookalike_pairs_share_their_observations():
    from synthesis.engines.knowledge.solve import _lookalike_pairs

    system = grid_robot_system(6, seed=2, start=[(0, 0), (2, 0), (4, 0), (5, 5)])
    for a, b in _lookalike_pairs(system):
        assert a != b and a in system.initial and b in system.initial
        assert (system.observations[a] == system.observations[b]).all()


def test_auto_uses_hulls_only_on_a_colour_grid_with_ambiguous_cells():
    n = 6
    kw = dict(headings=4, seed=1, pickup=[(0, 0)], dropoff=[(5, 5)])
    plain = grid_robot_system(n, **kw)
    assert solve(plain, DEFAULT_TASK).report["knowledge"] == "exact"  # no grid geometry
    on_grid = solve(_with_grid(plain, n, 4), DEFAULT_TASK).report  # one colour per cell
    assert on_grid["knowledge"] == "exact" and on_grid["heuristic"] == "size"
    res = solve(_with_grid(grid_robot_system(n, ambiguous=0.5, **kw), n, 4), DEFAULT_TASK)
    first = res.report.get("attempts", [res.report])[0]
    assert first["knowledge"] == "hull" and res.report["heuristic"] == "distance"


def test_unknown_options_are_refused_by_name():
    system = grid_robot_system(4, seed=0)
    with pytest.raises(ValueError, match="knowledge option 'boxes'"):
        solve(system, DEFAULT_TASK, knowledge="boxes")
    with pytest.raises(ValueError, match="heuristic option 'astar'"):
        solve(system, DEFAULT_TASK, heuristic="astar")
    with pytest.raises(ValueError, match="grid abstraction"):
        solve(system, DEFAULT_TASK, knowledge="hull")


def test_position_store_interns_equal_keys_once():
    rng = np.random.default_rng(0)
    store = PositionStore()
    seen: dict[tuple[int, ...], int] = {}
    for _ in range(60):  # batches that grow the arena, the index and the hash table
        keys = []
        for _ in range(int(rng.integers(1, 400))):
            k = np.unique(rng.integers(0, 30, size=int(rng.integers(1, 5))))
            o = k[: int(rng.integers(0, len(k) + 1))]
            keys.append(np.concatenate(([len(k)], k, o)).astype(np.int32))
        rec = np.concatenate(([0], np.cumsum([len(k) for k in keys])))
        ids = store.intern(np.concatenate(keys), rec)
        for key, p in zip(keys, ids.tolist(), strict=True):
            t = tuple(key.tolist())
            assert seen.setdefault(t, p) == p
            assert tuple(store.key(p).tolist()) == t
    assert store.n == len(seen) + 1  # and the root
    distinct_k = {t[1 : 1 + t[0]] for t in seen}
    assert store.distinct_knowledge() == len(distinct_k)
    p = next(iter(seen.values()))
    t = next(iter(seen))
    assert store.knowledge(p).tolist() == list(t[1 : 1 + t[0]])
    assert store.breakpoint(p).tolist() == list(t[1 + t[0] :])


def paper_system(layout: str = "paper3x3_ongrid") -> tuple[FiniteSystem, str]:
    """The abstraction of ``ABoCD-Tiles-v0`` on a built-in layout, and its task."""
    import gymnasium as gym

    import abocd_gym  # noqa: F401
    from synthesis.abstraction.problem_abstraction import abstract_problem

    env = gym.make("ABoCD-Tiles-v0", layout=layout)
    problem = env.unwrapped.control_problem
    env.close()
    return abstract_problem(problem), problem.formula


def test_auto_moves_on_to_hulls_when_exact_knowledge_does_not_close(monkeypatch) -> None:
    import synthesis.engines.knowledge.solve as knowledge_solve

    system, formula = paper_system()
    # one reading per cell (tile edges on the grid): auto starts with exact knowledge
    assert not (np.asarray(system.observations).sum(axis=1) > 1).any()
    full = solve(system, formula, timeout=120)
    assert full.realizable and "attempts" not in full.report  # closed within the budget
    assert full.report["knowledge"] == "exact"
    monkeypatch.setattr(knowledge_solve, "EXACT_FIRST_POSITIONS", 50)
    res = solve(system, formula, timeout=120)
    first, second = res.report["attempts"][:2]
    assert first == {
        "knowledge": "exact",
        "realizable": None,
        "positions": first["positions"],
        "stopped": "max_positions",
    }
    assert second["knowledge"] == "hull"
    assert res.realizable and res.report["knowledge"] == "hull"
    assert certify(system, res.mealy, formula).ok
    # explicit settings are not overridden
    exact = solve(system, formula, timeout=120, knowledge="exact")
    assert "attempts" not in exact.report and exact.report["knowledge"] == "exact"
