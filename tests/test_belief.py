"""The belief observation: the tracked knowledge set always holds the true (cell, task state)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import abocd_gym  # noqa: F401
from baselines.agents.belief import BeliefError, BeliefObservation, KnowledgeTracker
from baselines.agents.ppo import env_wrapper
from synthesis.abstraction.problem_abstraction import build_problem_abstraction


def _true_cell(grid, state: np.ndarray) -> int:
    return int(grid.points_to_ids(grid.wrap(np.asarray(state, float)[None, :]), check=False)[0])


@pytest.mark.parametrize("env_id", ["ABoCD-Tiles-v0", "ABoCD-PaperTiles-v0"])
def test_true_pair_is_always_in_the_belief(env_id: str) -> None:
    env = BeliefObservation(gym.make(env_id))
    grid = env.grid
    rng = np.random.default_rng(0)
    sizes = []
    for ep in range(6):
        obs, info = env.reset(seed=100 + ep)
        assert env.observation_space.contains(obs)
        for _ in range(120):
            cell = _true_cell(grid, env.unwrapped.state)
            assert env.tracker.contains(cell, info["automaton_state"])
            sizes.append(env.tracker.n_pairs)
            obs, _, term, trunc, info = env.step(int(rng.integers(3)))
            if term or trunc:
                break
        assert env.tracker.lost == 0  # the edge moves are tracked, never given up
    # the colour localises: the set is not the whole state space, and it is not one pair always
    assert max(sizes) < env.tracker.system.n_states
    assert len(set(sizes)) > 1


def test_ambiguous_predicates_give_several_task_states() -> None:
    # on the paper-form floor the regions' edges lie inside cells: some pair sets hold more than
    # one monitor state for a cell
    env = BeliefObservation(gym.make("ABoCD-PaperTiles-v0"))
    rng = np.random.default_rng(1)
    multi = False
    for ep in range(8):
        env.reset(seed=ep)
        for _ in range(200):
            m = env.tracker.qmask
            multi |= bool(np.any(m & (m - 1)))
            _, _, term, trunc, _ = env.step(int(rng.integers(3)))
            if term or trunc:
                break
    assert multi


def test_encoding_summarises_and_maps_the_pairs() -> None:
    env = BeliefObservation(gym.make("ABoCD-Tiles-v0"))
    grid = env.grid
    rng = np.random.default_rng(5)
    obs, _ = env.reset(seed=3)
    # summary: mean x, y, cos, sin, 3 monitor-state shares, std x, y, size; then
    # 40 x 40 positions (the arena's 32 x 32 and 0.5 m around it) coarsened by 3, 4 headings,
    # 3 monitor states
    assert obs.shape == (10 + 3 * 14 * 14 * 4,)
    singles = 0
    for _ in range(150):
        t = env.tracker
        centres = grid.ids_to_points(t.cells)
        assert np.allclose(obs[:2], centres[:, :2].mean(axis=0), atol=1e-5)
        assert 1 <= obs[10:].sum() <= t.n_pairs
        assert abs(obs[4:7].max() - 1.0) < 1e-6 or t.cells.size > 1
        if t.cells.size == 1:  # localised: the summary is the cell and its monitor state
            singles += 1
            c = centres[0]
            assert np.allclose(obs[2:4], [np.cos(c[2]), np.sin(c[2])], atol=1e-5)
            assert np.allclose(obs[7:9], 0.0)
        obs, _, term, trunc, _ = env.step(int(rng.integers(3)))
        if term or trunc:
            obs, _ = env.reset(seed=int(rng.integers(1000)))
    assert singles > 0


def test_the_enlarged_grid_models_every_move_from_the_arena() -> None:
    from baselines.agents.belief import tracking_problem

    env = gym.make("ABoCD-PaperTiles-v0")
    problem = env.unwrapped.control_problem
    own = build_problem_abstraction(problem)
    assert (np.diff(own.to_finite_system().succ_ptr) == 0).any()  # the edge disables inputs
    big = build_problem_abstraction(tracking_problem(problem))
    system = big.to_finite_system()
    centres = big.grid.points()
    lo, hi = env.unwrapped.layout.arena.lo, env.unwrapped.layout.arena.hi
    # every cell that meets the arena has every input enabled
    half = big.grid.eta[:2] / 2
    meets = np.all((centres[:, :2] + half > lo) & (centres[:, :2] - half < hi), axis=1)
    enabled = np.diff(system.succ_ptr).reshape(-1, system.n_inputs) > 0
    assert enabled[meets].all()
    assert big.grid.size > own.grid.size


def test_impossible_reading_is_refused() -> None:
    env = gym.make("ABoCD-Tiles-v0")
    system = build_problem_abstraction(env.unwrapped.control_problem).to_finite_system()
    tr = KnowledgeTracker(system, env.unwrapped.task.monitor)
    starts = system.observations[np.asarray(system.initial)]
    never = np.flatnonzero(~starts.any(axis=0))
    if never.size:
        with pytest.raises(BeliefError, match="impossible"):
            tr.reset(int(never[0]))
    tr.reset(int(np.flatnonzero(starts.any(axis=0))[0]))
    seen = system.observations[tr.cells].any(axis=0)
    # after one step, a colour no successor of the start cells can show is refused
    nxt = np.unique(np.concatenate([system.successors(int(c), 0) for c in tr.cells]))
    absent = np.flatnonzero(~system.observations[nxt].any(axis=0))
    assert seen.any()
    if absent.size:
        with pytest.raises(BeliefError, match="does not cover"):
            tr.step(0, int(absent[0]))


def test_belief_variant_wraps_with_the_belief() -> None:
    wrap = env_wrapper("belief")
    env = wrap(gym.make("ABoCD-Tiles-v0"))
    assert isinstance(env, BeliefObservation)
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32
