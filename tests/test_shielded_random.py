"""Random inside the shield: never violates, only allowed inputs, repeatable, and a study row."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.agents.shielded_random import ShieldedRandomPolicy
from baselines.evaluation.budgets import get_budget
from baselines.evaluation.harness import evaluate
from baselines.evaluation.study.plan import plan_runs

SMALL = "ABoCD-PointTiles-v0"


def test_shielded_random_never_violates_and_repeats() -> None:
    a = evaluate(ShieldedRandomPolicy(seed=0), SMALL, episodes=8, seed=50)
    b = evaluate(ShieldedRandomPolicy(seed=0), SMALL, episodes=8, seed=50)
    assert a.violations == 0 and a.violation_rate == 0.0
    assert [r.steps for r in a.records] == [r.steps for r in b.records]
    assert [r.cycles for r in a.records] == [r.cycles for r in b.records]
    plain = evaluate(ShieldedRandomPolicy(seed=1), SMALL, episodes=8, seed=50)
    assert [r.ret for r in plain.records] != [r.ret for r in a.records]


def test_shielded_random_draws_only_allowed_inputs() -> None:
    import gymnasium as gym

    import abocd_gym  # noqa: F401

    pol = ShieldedRandomPolicy(seed=3)
    env = pol.env_wrapper(gym.make(SMALL))
    pol.seed_episode(0)
    obs, _ = env.reset(seed=0)
    seen = set()
    for _ in range(200):
        mask = pol._shield.action_masks()
        a, _ = pol.predict(obs)
        assert mask[a]
        seen.add(a)
        obs, _, term, trunc, info = env.step(a)
        assert not info["shield_override"]
        if term or trunc:
            obs, _ = env.reset(seed=1)
    assert len(seen) > 1  # random, not the first allowed input


def test_predict_needs_the_wrapped_environment() -> None:
    with pytest.raises(RuntimeError, match="wrapped"):
        ShieldedRandomPolicy().predict(np.int64(0))


def test_study_plans_the_row_with_a_shielded_variant() -> None:
    with_shield = plan_runs(SMALL, get_budget("smoke", policies=["shielded"]))
    without = plan_runs(SMALL, get_budget("smoke", policies=["mlp"]))
    assert [r.row for r in with_shield][-1] == "shielded-random"
    assert "shielded-random" not in [r.row for r in without]


def test_compare_adds_random_inside_the_shield(tmp_path) -> None:
    from baselines.evaluation.compare import CompareConfig, run_compare

    budget = get_budget(
        "smoke", timesteps=256, episodes=6, policies=("shielded",), synthesis_timeout_s=20.0
    )
    config = CompareConfig(SMALL, tmp_path, budget, progress=False, workers=1, plots=False)
    doc = run_compare(config).to_dict()["policies"]
    assert list(doc) == ["certified", "ppo-shielded", "shielded-random", "random"]
    row = doc["shielded-random"]
    assert row["available"] and row["metrics"]["violation_rate"] == 0.0
    assert doc["random"]["metrics"]["violation_rate"] > 0.0
