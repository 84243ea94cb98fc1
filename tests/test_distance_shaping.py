"""Potential-based distance shaping: path distances around obstacles, phi = 0 at termination."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import abocd_gym  # noqa: F401
from abocd_gym.distance import progress_letters

TILES = "ABoCD-Tiles-v0"


def test_path_distance_goes_around_the_pillar() -> None:
    env = gym.make(TILES, distance_shaping=1.0).unwrapped
    field, task = env.distance_field, env.task
    q = task.monitor.initial  # the automaton waits for drop-off first (see test_task_reward)
    assert progress_letters(task, q)
    inside = np.array([3.5, 1.5])  # in the drop-off box
    behind = np.array([1.0, 1.0])  # south-west of the pillar, drop-off is east
    west = np.array([0.9, 2.1])  # west of the pillar: the straight line crosses it
    assert field.path_distance(inside, q) == 0.0
    straight = float(np.linalg.norm(np.array([2.8125, 2.0]) - west))
    assert field.path_distance(west, q) > straight + 0.1
    assert field.potential(inside, q) > field.potential(behind, q) > 0.0
    assert math.isinf(field.path_distance(np.array([2.0, 2.0]), q))  # inside the pillar


def test_shaping_is_potential_based_and_zero_at_termination() -> None:
    plain = gym.make(TILES)
    shaped = gym.make(TILES, distance_shaping=1.0)
    assert plain.unwrapped.distance_field is None  # off by default: the reward is unchanged
    f, gamma = shaped.unwrapped.distance_field, shaped.unwrapped.task.gamma
    plain.reset(seed=3)
    shaped.reset(seed=3)
    u = shaped.unwrapped
    phi = f.potential(u.state, u.automaton_state)
    for _ in range(300):  # straight ahead until the wall: same disturbances in both
        _, r0, term, trunc, _ = plain.step(0)
        _, r1, term1, _, _ = shaped.step(0)
        assert term == term1
        phi2 = 0.0 if term else f.potential(u.state, u.automaton_state)
        assert r1 - r0 == pytest.approx(gamma * phi2 - phi, abs=1e-12)
        phi = phi2
        if term or trunc:
            break
    assert term and r0 == -1.0  # it ended on a violation, where phi(s') = 0


def test_probe_splits_a_certified_run_into_task_and_shaping_reward() -> None:
    """The shaping probe on the study's committed controller: the shaping leaves the dynamics
    alone (the lockstep check), keeps the task's reward, and pays less than the task's +1 on a
    cycle-completing step, where the potential drops to the next region's."""
    from baselines.evaluation.shaping_probe import probe_shaping, study_controller

    ctrl = study_controller(TILES)
    res = probe_shaping(TILES, ctrl, episodes=2, shaping=1.0)
    assert res.cycles_per_episode >= 2 and res.accepting_steps >= 4
    assert res.task_return == pytest.approx(res.cycles_per_episode)
    acc = res.reward_on_accepting_step
    assert acc.unshaped == 1.0
    assert acc.shaped_min is not None and acc.shaped_mean is not None
    assert acc.shaped_max is not None
    assert 0.0 < acc.shaped_min <= acc.shaped_mean <= acc.shaped_max < 1.0
    half = probe_shaping(TILES, ctrl, episodes=2, shaping=0.5)  # the term is linear in k
    assert half.shaping_return == pytest.approx(res.shaping_return / 2, rel=1e-6)
    assert res.to_dict()["reward_on_accepting_step"]["unshaped"] == 1.0


def _discounted_shaping(env_kwargs: dict, gamma: float, steps: int = 120) -> tuple[float, float]:
    """The shaping terms of a circling run (always the left arc) discounted at ``gamma``, and
    ``gamma**T phi(s_T) - phi(s_0)``, what they telescope to when the shaping's discount is the
    learner's."""
    plain = gym.make(TILES, **{k: v for k, v in env_kwargs.items() if k != "distance_shaping"})
    shaped = gym.make(TILES, **env_kwargs)
    plain.reset(seed=5)
    shaped.reset(seed=5)
    u = shaped.unwrapped
    phi0 = phi = u.distance_field.potential(u.state, u.automaton_state)
    total, t = 0.0, 0
    for t in range(steps):
        _, r0, term, trunc, _ = plain.step(1)
        _, r1, _, _, _ = shaped.step(1)
        total += gamma**t * (r1 - r0)
        phi = 0.0 if term else u.distance_field.potential(u.state, u.automaton_state)
        if term or trunc:
            break
    return total, gamma ** (t + 1) * phi - phi0


def test_shaped_training_envs_discount_the_shaping_as_the_learner_does() -> None:
    """Ng et al.'s shaping leaves the optimal policies alone only at the learner's discount.
    ``training_env_kwargs`` gives a shaped environment the learner's gamma, so the discounted
    shaping of a run telescopes; at the environments' default (0.99) under a 0.995 learner it
    does not, and circling costs ``(0.99 - 0.995) * phi`` a step, a pull away from the goal."""
    from baselines.agents.ppo import ENV_SHAPING_GAMMA, training_env_kwargs

    learner = 0.995
    kw = training_env_kwargs("mlp+shaping", None, learner)
    assert kw == {"distance_shaping": 1.0, "shaping_gamma": learner}
    assert gym.make(TILES, **kw).unwrapped.task.gamma == learner
    total, telescoped = _discounted_shaping(kw, learner)
    assert total == pytest.approx(telescoped, abs=1e-9)
    mismatched, telescoped = _discounted_shaping({"distance_shaping": 1.0}, learner)
    assert mismatched < telescoped - 1e-3  # the per-step drain of the wrong discount
    # the default discount adds nothing: the records hashed on these keyword arguments keep
    # their digests; an unshaped run and an explicit choice are left alone
    assert training_env_kwargs("mlp+shaping", None, ENV_SHAPING_GAMMA) == {"distance_shaping": 1.0}
    assert training_env_kwargs("mlp", None, learner) == {}
    explicit = {"distance_shaping": 2.0, "shaping_gamma": 0.9}
    assert training_env_kwargs("mlp", explicit, learner) == explicit


def test_train_ppo_discounts_the_shaping_as_its_learner(tmp_path) -> None:
    """Whoever calls ``train_ppo`` (the CLI, a script), a shaped run is discounted at the
    learner's gamma and records it; a discount named against the learner's is warned about."""
    import dataclasses
    import json

    import torch

    from baselines.agents.ppo import default_hyper, train_ppo

    torch.set_num_threads(1)
    hyper = dataclasses.replace(default_hyper("mlp", 64), gamma=0.995)
    res = train_ppo(
        "ABoCD-PointTiles-v0", "mlp", 64, 0, tmp_path / "a", {"distance_shaping": 1.0},
        progress=False, hyper=hyper,
    )  # fmt: skip
    config = json.loads((res.out_dir / "config.json").read_text())
    assert config["env_kwargs"] == {"distance_shaping": 1.0, "shaping_gamma": 0.995}
    with pytest.warns(UserWarning, match="differs from the learner's gamma"):
        train_ppo(
            "ABoCD-PointTiles-v0", "mlp", 64, 0, tmp_path / "b",
            {"distance_shaping": 1.0, "shaping_gamma": 0.99}, progress=False, hyper=hyper,
        )  # fmt: skip
