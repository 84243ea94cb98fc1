"""Mealy minimisation by partition refinement."""

from __future__ import annotations

import numpy as np

from synthesis.certificate import certify
from synthesis.controller.mealy import MealyMachine
from synthesis.controller.minimize import equivalent, minimize_mealy, reachable_part
from synthesis.engines.knowledge.solve import solve
from synthesis.examples.grid_robot import DEFAULT_TASK, grid_robot_system


def _random_machine(rng: np.random.Generator, n: int, n_obs: int, n_act: int, p_undef: float):
    action = rng.integers(0, n_act, (n, n_obs))
    nxt = rng.integers(0, n, (n, n_obs))
    undef = rng.random((n, n_obs)) < p_undef
    action[undef] = -1
    nxt[undef] = -1
    return MealyMachine(n, n_obs, 0, action, nxt)


def _blow_up(m: MealyMachine, copies: int, rng: np.random.Generator) -> MealyMachine:
    """An equivalent machine with ``copies`` copies of every state, wired at random."""
    n = m.n_states
    big_n = n * copies
    action = np.repeat(m.action, copies, axis=0)
    nxt = np.full((big_n, m.n_observations), -1, np.int64)
    for z in range(big_n):
        for y in range(m.n_observations):
            t = m.next_state[z // copies, y]
            if t >= 0:
                nxt[z, y] = t * copies + rng.integers(0, copies)
    return MealyMachine(big_n, m.n_observations, m.initial * copies, action, nxt)


def test_copies_collapse_to_the_minimal_machine():
    rng = np.random.default_rng(0)
    for _ in range(20):
        m = minimize_mealy(_random_machine(rng, 6, 3, 3, 0.2))
        big = _blow_up(m, 4, rng)
        small = minimize_mealy(big)
        assert equivalent(small, big)
        assert small.n_states == m.n_states


def test_minimal_machine_is_equivalent_and_not_larger():
    rng = np.random.default_rng(1)
    for _ in range(50):
        m = _random_machine(rng, 12, 2, 2, 0.3)
        small = minimize_mealy(m)
        assert equivalent(small, m)
        assert small.n_states <= reachable_part(m).n_states
        # already minimal: minimising again changes nothing
        assert minimize_mealy(small).n_states == small.n_states


def test_inequivalent_states_stay_apart():
    # a 3-cycle whose outputs differ only in state 2: nothing merges
    m = MealyMachine(3, 1, 0, [[0], [0], [1]], [[1], [2], [0]])
    assert minimize_mealy(m).n_states == 3
    # all outputs equal: one state
    m = MealyMachine(3, 1, 0, [[0], [0], [0]], [[1], [2], [0]])
    assert minimize_mealy(m).n_states == 1


def test_undefined_is_a_value_of_its_own_by_default():
    # states 0 and 1 differ only where 1 is undefined
    m = MealyMachine(2, 2, 0, [[0, 1], [0, -1]], [[1, 0], [0, -1]])
    assert minimize_mealy(m).n_states == 2
    merged = minimize_mealy(m, dont_care=True)
    assert merged.n_states == 1
    # the don't-care merge agrees with m wherever m is defined
    assert merged.action[0, 0] == 0 and merged.action[0, 1] == 1


def test_unreachable_states_are_dropped():
    m = MealyMachine(3, 1, 0, [[0], [1], [1]], [[0], [2], [1]])
    assert minimize_mealy(m).n_states == 1


def test_certified_controller_stays_certified():
    system = grid_robot_system(6, seed=2)
    res = solve(system, DEFAULT_TASK, minimize=False)
    assert res.realizable
    for dc in (False, True):
        small = minimize_mealy(res.mealy, dont_care=dc)
        assert small.n_states <= res.mealy.n_states
        assert certify(system, small, DEFAULT_TASK).ok
