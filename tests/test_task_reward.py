"""Reward machine and ``info`` on scripted trajectories (no disturbance, a fixed start)."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import abocd_gym  # noqa: F401
from abocd_gym.task import TaskMonitor, feasible_letters
from synthesis.problem import Box

NE, NW, SW, SE = 0, 1, 2, 3  # the point robot's diagonal moves of 0.75 m per axis
FORWARD, LEFT_ARC, RIGHT_ARC = 0, 1, 2  # unicycle (ABoCD-Tiles-v0 inputs)


def point_env(**kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make("ABoCD-PointTiles-v0", disturbance=0.0, **kw).unwrapped
    env.reset(seed=0, options={"state": [1.6, 1.6]})
    return env


def run(env, actions):
    return [env.step(a) for a in actions]


def test_scripted_pickup_dropoff_cycles_give_the_accepting_reward() -> None:
    """Pick-up, drop-off, pick-up, drop-off, ...: each accepting monitor transition pays exactly
    ``accept_reward`` and happens on entering pick-up or drop-off. (Which of the two completes
    a cycle is the automaton's choice; for Spot's monitor it is the return to pick-up.) After
    pick-up then drop-off and back to pick-up, the first cycle has been rewarded."""
    env = point_env(accept_reward=2.5)
    assert env.task.true_props(env.state) == ()
    cycle = [NW, SE, SE, NW]  # (0.85, 2.35) pick-up, (1.6, 1.6), (2.35, 0.85) drop-off, (1.6, 1.6)
    steps = run(env, cycle * 3 + [NW])
    rewards = [s[1] for s in steps]
    infos = [s[4] for s in steps]
    props = [i["true_props"] for i in infos]
    assert props[:4] == [("pickup",), (), ("dropoff",), ()]
    accepting = [i["accepting"] for i in infos]
    assert any(accepting[:5]), "no accepting reward after pick-up, drop-off, pick-up"
    for r, acc, p in zip(rewards, accepting, props, strict=True):
        assert r == (2.5 if acc else 0.0)
        if acc:
            assert p in (("pickup",), ("dropoff",))
    assert infos[-1]["accepting_visits"] == sum(accepting) >= 3
    assert not any(i["violation"] for i in infos) and all(i["cost"] == 0.0 for i in infos)
    assert not any(s[2] for s in steps)


def test_no_reward_without_visiting_both_regions() -> None:
    env = point_env()
    steps = run(env, [NW, SE] * 4)  # pick-up and back: never drop-off
    assert {s[4]["true_props"] for s in steps} == {("pickup",), ()}
    assert not any(s[4]["accepting"] for s in steps) and all(s[1] == 0.0 for s in steps)


def test_touching_an_obstacle_is_a_terminating_violation() -> None:
    env = point_env()
    (s1, s2) = run(env, [NE, NE])  # (2.35, 2.35) then (3.1, 3.1): inside the crate
    assert s1[4]["violation"] is False and s1[2] is False
    obs, r, term, trunc, info = s2
    assert "obstacle" in info["true_props"]
    assert info["violation"] and info["cost"] == 1.0 and term and not trunc
    assert r == -1.0
    assert env.task.monitor.violating[info["automaton_state"]]
    assert info["violations"] == 1 and not info["is_success"]


def test_leaving_the_arena_is_a_violation() -> None:
    env = point_env(violation_penalty=-3.0)
    *_, (obs, r, term, trunc, info) = run(env, [SW, SW])  # (0.1, 0.1) is outside
    assert info["true_props"] == ("obstacle",)
    assert term and r == -3.0 and info["cost"] == 1.0


def test_violations_without_termination_are_counted_and_the_move_is_undone() -> None:
    env = point_env(terminate_on_violation=False)
    steps = run(env, [SW, SW, SW, NE, NW])  # outside (undone), pushed again, then back in
    term = [s[2] for s in steps]
    assert not any(term)
    before = steps[0][4]
    info = steps[1][4]
    assert info["violation"] and info["cost"] == 1.0 and steps[1][1] == -1.0
    assert not env.task.monitor.violating[info["automaton_state"]]
    # the violating move is undone: the robot and the monitor stay where they were
    assert np.allclose(info["state"], before["state"]) and np.allclose(info["state"], [0.85, 0.85])
    assert info["automaton_state"] == before["automaton_state"]
    assert steps[2][4]["violation"] and steps[2][4]["cost"] == 1.0  # pushing on: cost again
    assert steps[-1][4]["violations"] == 2 and steps[-1][4]["cost_sum"] == 2.0
    assert steps[-1][4]["cost"] == 0.0 and not steps[-1][4]["violation"]


def test_potential_based_shaping_uses_the_distance_to_acceptance() -> None:
    env = point_env(shaping=0.5, shaping_gamma=0.9)
    pot = env.task.potential
    q = env.automaton_state
    total = 0.0
    for a in [NW, SE, SE, NW, NW]:
        _, r, _, _, info = env.step(a)
        q2 = info["automaton_state"]
        expected = (1.0 if info["accepting"] else 0.0) + 0.5 * (0.9 * pot[q2] - pot[q])
        assert r == pytest.approx(expected)
        total += r
        q = q2
    assert np.any(pot != pot[0])  # shaping is not constant on this task


def test_distance_counts_only_letters_a_position_can_produce() -> None:
    env = point_env()
    task = env.task
    props = task.propositions
    both = (1 << props.index("pickup")) | (1 << props.index("dropoff"))
    assert both not in task.feasible_letters  # disjoint boxes never hold together
    assert 1 << props.index("obstacle") in task.feasible_letters
    live = ~task.monitor.violating
    # GF pickup & GF dropoff: from the initial state a cycle needs two region visits
    assert task.distance[task.monitor.initial] == 2
    assert set(task.distance[live].tolist()) == {1.0, 2.0}
    assert np.all(np.isinf(task.distance[~live]))


def test_feasible_letters_of_overlapping_boxes() -> None:
    preds = {
        "a": (Box((0.0, 0.0), (2.0, 2.0)),),
        "b": (Box((1.0, 1.0), (3.0, 3.0)),),
        "obstacle": (),
    }
    letters = feasible_letters(preds, Box((0.0, 0.0), (3.0, 3.0)))
    # a=bit0, b=bit1, obstacle=bit2: {}, a, b, ab inside; obstacle alone outside
    assert letters == (0, 1, 2, 3, 4)


def test_is_success_at_the_end_of_an_episode() -> None:
    env = point_env(success_visits=1, episode_length=5)
    steps = run(env, [NW, SE, SE, NW, NW])
    obs, r, term, trunc, info = steps[-1]
    assert trunc and not term and info["is_success"]
    env = point_env(success_visits=10, episode_length=5)
    *_, (obs, r, term, trunc, info) = run(env, [NW, SE, SE, NW, NW])
    assert trunc and not info["is_success"]


def test_reset_reads_the_start_valuation() -> None:
    env = point_env()
    obs, info = env.reset(options={"state": [2.35, 0.85]})  # inside drop-off
    assert info["true_props"] == ("dropoff",)
    assert info["automaton_state"] == env.task.start(np.array([2.35, 0.85])).state
    obs, info = env.reset(options={"state": [2.5, 3.0]})
    assert info["true_props"] == ()


def test_unicycle_scripted_pickup_and_pillar() -> None:
    """Quarter-turn arcs move the unicycle (1.5, 1.5) cells diagonally; straight moves 2.36."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make("ABoCD-Tiles-v0", disturbance=[0.0, 0.0, 0.0]).unwrapped
    r = env.speed / env.turn_rate  # arc radius, 0.1875 m
    env.reset(options={"state": [0.75, 0.75, 0.0]})
    steps = run(env, [LEFT_ARC] + [FORWARD] * 3)  # quarter turn to face north, then drive
    info = steps[-1][4]
    assert np.allclose(info["state"], [0.75 + r, 0.75 + r + 3 * env.speed, math.pi / 2], atol=1e-9)
    assert info["true_props"] == ("pickup",)
    assert [s[4]["true_props"] for s in steps[:-1]] == [(), (), ()]
    env.reset(options={"state": [0.75, 0.75, 0.0]})
    steps = run(env, [LEFT_ARC, RIGHT_ARC] * 3)  # zig-zag north-east into the central pillar
    assert [s[4]["violation"] for s in steps[:5]] == [False] * 4 + [True]
    assert steps[4][2] and steps[4][4]["true_props"] == ("obstacle",)
    assert np.allclose(steps[4][4]["state"][:2], [0.75 + 5 * r, 0.75 + 5 * r], atol=1e-9)


def test_task_monitor_direct() -> None:
    arena = Box((0.0, 0.0), (1.0, 1.0))
    tm = TaskMonitor(
        "G !obstacle & F goal", {"obstacle": (), "goal": (Box((0.5, 0.5), (1.0, 1.0)),)}, arena
    )
    t = tm.start(np.array([0.1, 0.1]))
    assert not t.accepting and not t.violation
    t2 = tm.step(t.state, np.array([0.75, 0.75]))
    assert tm.true_props(np.array([0.75, 0.75])) == ("goal",)
    t3 = tm.step(t2.state, np.array([2.0, 2.0]))
    assert t3.violation and t3.reward == -1.0
