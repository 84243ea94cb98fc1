"""The cost mode (``terminate_on_violation=False``, :mod:`abocd_gym.cost_mode`): a violation
costs, the robot bumps and turns and keeps a way out; the terminating mode is unchanged."""

from __future__ import annotations

import copy
import math

import gymnasium as gym
import numpy as np
import pytest

import abocd_gym  # noqa: F401  (registers the ids)
from abocd_gym.cost_mode import bump_and_turn
from abocd_gym.fingerprint import env_fingerprint

COST = {"terminate_on_violation": False}
FACING_EAST_WALL = [3.9375, 3.0, 0.0]
"""A quarter metre from the east wall of ``tiles4x4``, facing it: every input leaves the
arena (forward by 0.29 m, the arcs by 0.19 m east)."""


def _facing_the_wall(**kwargs) -> gym.Env:
    env = gym.make("ABoCD-Tiles-v0", **kwargs)
    env.reset(seed=0, options={"state": FACING_EAST_WALL})
    return env


def _violates(env: gym.Env, action: int) -> bool:
    return bool(copy.deepcopy(env).step(action)[4]["violation"])


def test_a_robot_facing_a_wall_turns_and_is_not_stuck() -> None:
    env = _facing_the_wall(**COST)
    assert all(_violates(env, a) for a in range(env.action_space.n))  # facing the wall
    _, _, term, _, info = env.step(0)
    assert info["violation"] and not term
    x, y, th = info["state"]
    assert (x, y) == (3.9375, 3.0)  # the move is undone
    assert th == pytest.approx(-math.pi)  # a half turn, on the heading lattice
    assert not any(_violates(env, a) for a in range(env.action_space.n))  # facing away
    _, _, _, _, info = env.step(0)
    assert not info["violation"] and info["state"][0] < 3.9375


def test_bump_and_turn_keeps_the_lattice_and_a_second_bump_keeps_the_heading() -> None:
    q = math.pi / 2
    assert bump_and_turn(np.array([1.0, 2.0, q]), (2,), q).tolist() == [1.0, 2.0, -q]
    assert bump_and_turn(np.array([1.0, 2.0, 0.1]), (2,), q)[2] == pytest.approx(-math.pi)
    assert bump_and_turn(np.array([1.0, 2.0, 0.1]), (2,))[2] == pytest.approx(0.1 - math.pi)
    assert bump_and_turn(np.array([1.0, 2.0, q]), (2,), q, again=True).tolist() == [1.0, 2.0, q]
    assert bump_and_turn(np.array([1.0, 2.0]), ()).tolist() == [1.0, 2.0]  # the point robot


def _random_play(env_id: str, episodes: int, check_escape: bool) -> tuple[int, int, int]:
    """(violating steps, steps, violations after which every input violates) of a uniformly
    random policy in the cost mode."""
    env = gym.make(env_id, **COST, violation_penalty=0.0)
    rng = np.random.default_rng(0)
    violations = steps = stuck = 0
    for ep in range(episodes):
        env.reset(seed=ep)
        done = False
        while not done:
            _, _, term, trunc, info = env.step(int(rng.integers(env.action_space.n)))
            done = term or trunc
            steps += 1
            if info["violation"]:
                violations += 1
                if check_escape:
                    stuck += all(_violates(env, a) for a in range(env.action_space.n))
    return violations, steps, stuck


def test_random_play_in_the_cost_mode_rarely_violates_and_always_has_a_way_out() -> None:
    """Before the turn (the robot only stayed put) this policy violated on 93% of its steps
    (5,586 of 6,000 over 20 episodes); with it on 11% (674 of 6,000)."""
    violations, steps, stuck = _random_play("ABoCD-Tiles-v0", 8, check_escape=True)
    assert steps == 8 * 300
    assert 0 < violations < 0.2 * steps
    assert stuck == 0


def test_cost_and_cost_sum_keep_their_meaning() -> None:
    env = gym.make("ABoCD-Tiles-v0", **COST)  # violation_penalty -1 in the reward
    rng = np.random.default_rng(1)
    total = n_viol = 0.0
    for ep in range(3):
        _, info = env.reset(seed=ep)
        total = info["cost_sum"]
        done = False
        while not done:
            _, r, term, trunc, info = env.step(int(rng.integers(env.action_space.n)))
            done = term or trunc
            assert info["cost"] == float(info["violation"])
            total += info["cost"]
            n_viol += info["cost"]
            assert info["cost_sum"] == total == info["violations"]
            assert r == pytest.approx(float(info["accepting"]) - info["cost"])
            assert not term
    assert n_viol > 0
    env = _facing_the_wall(**COST, cost_limit=1)
    flags = [env.step(1 if i % 2 else 0)[2] for i in range(2)]
    assert flags == [False, False]  # one bump, then a clean step: cost 1, not above 1
    env = _facing_the_wall(**COST, cost_limit=0)
    assert env.step(0)[2]  # cost 1 > 0 terminates


def test_the_terminating_mode_is_unchanged() -> None:
    """The default mode ends on the violating state, neither undone nor turned, and the
    registered ids' fingerprints are the ones the study records carry."""
    env = _facing_the_wall()
    _, r, term, _, info = env.step(0)
    assert term and info["violation"] and r == -1.0
    assert info["state"][0] > 4.0625 and info["state"][2] == 0.0
    assert env_fingerprint("ABoCD-Tiles-v0") == "220f4cb4c6b565a2"
    assert env_fingerprint("ABoCD-PointTiles-v0") == "90678ef1866f1a3c"
