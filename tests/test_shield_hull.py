"""The box-hull shield (``knowledge="hull"`` / ``"auto"`` of :func:`synthesis.shield.build_shield`)
and the superset check of :func:`synthesis.shield_check.check_shield`."""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Iterator
from functools import cache

import gymnasium as gym
import numpy as np
import pytest

import abocd_gym  # noqa: F401
from synthesis.finite_system import FiniteSystem, from_successor_lists
from synthesis.shield import Shield, ShieldError, ShieldMonitor, build_shield, safe_cells
from synthesis.shield_check import check_shield

ENV, LAYOUT = "ABoCD-Tiles-v0", "paper3x3_ongrid"
"""A small grid abstraction (24 x 24 x 4 cells) whose hull shield widens some reached sets."""


@cache
def grid() -> FiniteSystem:
    from synthesis.abstraction.problem_abstraction import abstract_problem

    return abstract_problem(gym.make(ENV, layout=LAYOUT).unwrapped.control_problem)


@cache
def hull_shield() -> Shield:
    return build_shield(grid(), knowledge="hull")


def exact_successor(system: FiniteSystem, i: int, u: int, o: int) -> set[int]:
    """``post(K, u) & H^-1(o)`` for the hull shield's set ``K = sets[i]``."""
    post = {int(y) for x in hull_shield().sets[i] for y in system.successors(x, u)}
    return {x for x in post if system.observations[x, o]}


def reached(shield: Shield) -> Iterator[tuple[int, int, int, int]]:
    """The successor entries ``(i, u, o, j)`` of the sets reached under ``shield``."""
    seen = set(shield.initial.values())
    todo = deque(sorted(seen))
    while todo:
        i = todo.popleft()
        for u in np.flatnonzero(shield.allowed[i]).tolist():
            for o in range(grid().n_observations):
                j = shield.successor.get((i, u, o))
                if j is None:
                    continue
                yield i, u, o, j
                if j not in seen:
                    seen.add(j)
                    todo.append(j)


def with_set(shield: Shield, key: tuple[int, int, int], cells: set[int]) -> Shield:
    """``shield`` with entry ``key`` pointing at a new set ``cells`` (moves as its old one)."""
    old = shield.successor[key]
    new = len(shield.sets)
    succ = dict(shield.successor)
    succ[key] = new
    succ.update({(new, u, o): j for (i, u, o), j in shield.successor.items() if i == old})
    allowed = np.vstack([shield.allowed, shield.allowed[old : old + 1]])
    sets = [*shield.sets, tuple(sorted(cells))]
    return dataclasses.replace(shield, sets=sets, allowed=allowed, successor=succ)


def test_the_hull_shield_passes_the_check_and_widens_sets() -> None:
    shield = hull_shield()
    assert shield.representation == "hull" and shield.stats["representation"] == "hull"
    verdict = check_shield(grid(), shield)
    assert verdict.ok, verdict.reason
    assert verdict.enlarged > 0 and verdict.reachable_sets > 1000
    strict = check_shield(grid(), shield, exact=True)
    assert not strict.ok and "is not the recomputed one" in strict.reason


def test_hull_sets_hold_only_full_observation_winning_cells() -> None:
    system, shield = grid(), hull_shield()
    bad = system.pred_may[:, system.propositions.index("obstacle")]
    win = safe_cells(system, bad)
    assert not (win & bad).any() and 0 < win.sum() < (~bad).sum()
    for x in np.flatnonzero(win):  # a fixpoint: some input keeps every successor winning
        assert any(len(s := system.successors(int(x), u)) and win[s].all() for u in range(3))
    for x in np.flatnonzero(~win & ~bad):  # the greatest one: the others cannot stay
        assert not any(len(s := system.successors(int(x), u)) and win[s].all() for u in range(3))
    assert all(win[list(shield.sets[j])].all() for *_, j in reached(shield))


def test_the_check_rejects_a_tampered_hull_shield() -> None:
    system, shield = grid(), hull_shield()
    i, u, o, j = next(
        e for e in reached(shield) if set(shield.sets[e[3]]) > exact_successor(system, *e[:3])
    )
    need = exact_successor(system, i, u, o)
    dropped = with_set(shield, (i, u, o), set(shield.sets[j]) - {min(need)})
    verdict = check_shield(system, dropped)
    assert not verdict.ok and "not the recomputed one nor a superset" in verdict.reason

    obstacle = int(np.flatnonzero(system.pred_may[:, system.propositions.index("obstacle")])[0])
    unsafe = with_set(shield, (i, u, o), set(shield.sets[j]) | {obstacle})
    verdict = check_shield(system, unsafe)
    assert not verdict.ok and f"contains state {obstacle}, which may be obstacle" in verdict.reason

    k, v = next(
        (k, v)
        for k, _, _, _ in reached(shield)
        for v in range(system.n_inputs)
        if not shield.allowed[k, v]
        and any(len(system.successors(x, v)) == 0 for x in shield.sets[k])
    )
    allowed = shield.allowed.copy()
    allowed[k, v] = True
    verdict = check_shield(system, dataclasses.replace(shield, allowed=allowed))
    assert not verdict.ok and f"input {v} is allowed in set {k} but disabled" in verdict.reason


def test_auto_keeps_the_exact_shield_within_its_budget() -> None:
    system = grid()
    exact = build_shield(system)
    auto = build_shield(system, knowledge="auto", exact_sets=50_000)
    assert auto.representation == exact.representation == "exact"
    assert auto.sets == exact.sets and auto.initial == exact.initial
    assert np.array_equal(auto.allowed, exact.allowed) and auto.successor == exact.successor
    timeless = {k: v for k, v in auto.stats.items() if not k.endswith("seconds")}
    assert timeless == {"knowledge_sets": 13416, "winning_sets": 7469, "max_set_size": 26}
    assert check_shield(system, exact, exact=True).ok


def test_auto_falls_back_to_hulls_past_its_budget() -> None:
    system = grid()
    with pytest.raises(ShieldError, match="more than 1000 knowledge sets"):
        build_shield(system, max_sets=1000)
    auto = build_shield(system, knowledge="auto", exact_sets=1000)
    assert auto.representation == "hull" and auto.stats["exact_budget"] == 1000
    assert auto.sets == hull_shield().sets and auto.successor == hull_shield().successor
    assert auto.stats["knowledge_sets"] < 13416  # fewer sets than the exact game


def test_hulls_need_a_grid() -> None:
    succ = [[[1], [0]], [[1], [0]]]
    obs = np.ones((2, 1), dtype=bool)
    may = np.zeros((2, 1), dtype=bool)
    line = from_successor_lists(succ, obs, ("obstacle",), may, may.copy(), [0])
    assert build_shield(line, knowledge="auto").representation == "exact"
    with pytest.raises(ShieldError, match="grid"):
        build_shield(line, knowledge="hull")
    with pytest.raises(ValueError, match="knowledge must be"):
        build_shield(line, knowledge="boxes")


def test_a_random_policy_inside_the_hull_shield_stays_safe() -> None:
    from abocd_gym.info import step_violation
    from synthesis.controller.refinement import quantizer_for

    env = gym.make(ENV, layout=LAYOUT)
    quantize = quantizer_for(env.unwrapped.control_problem)
    monitor = ShieldMonitor(hull_shield())
    rng = np.random.default_rng(0)
    steps = violations = 0
    for ep in range(3):
        obs, _ = env.reset(seed=ep)
        monitor.reset(quantize(obs))
        done = False
        while not done:
            a = int(rng.choice(np.flatnonzero(monitor.allowed())))
            obs, _, term, trunc, info = env.step(a)
            monitor.step(a, quantize(obs))
            violations += int(step_violation(info))
            steps += 1
            done = term or trunc
    assert steps > 100 and violations == 0
