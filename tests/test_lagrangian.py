"""PPO-Lagrangian (:mod:`baselines.agents.ppo.lagrangian`): the multiplier's update, the
penalised reward, the training configuration and a smoke training run."""

from __future__ import annotations

import csv

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from baselines.agents.ppo import training_config, training_env_kwargs  # noqa: E402
from baselines.agents.ppo.lagrangian import (  # noqa: E402
    LAGRANGIAN_LOG,
    LagrangianSettings,
    Multiplier,
    penalised_rewards,
)
from baselines.common.digests import config_hash  # noqa: E402

torch.set_num_threads(1)


def test_the_multiplier_rises_over_the_limit_and_falls_to_zero_under_it() -> None:
    m = Multiplier(LagrangianSettings(cost_limit=1.0, multiplier_lr=0.1, initial_multiplier=0.5))
    assert m.update([2.0, 4.0]) == pytest.approx(0.7)  # mean 3 > 1: +0.1 * 2
    assert m.update([]) == pytest.approx(0.7)  # no finished episode: no update
    assert m.update([0.0]) == pytest.approx(0.6)  # 0 < 1: -0.1
    for _ in range(10):
        m.update([0.0])
    assert m.value == 0.0  # projected onto lambda >= 0
    d = Multiplier()  # the defaults: limit 1 per episode
    assert d.value == 1.0
    assert d.update([3.0]) == pytest.approx(1.1)
    assert d.update([0.0, 0.0]) == pytest.approx(1.05)
    with pytest.raises(ValueError):
        LagrangianSettings(multiplier_lr=0.0)


def test_the_reward_wrapper_subtracts_lambda_times_cost() -> None:
    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv

    import abocd_gym  # noqa: F401
    from baselines.agents.ppo.cost_penalty import CostPenalty

    r = penalised_rewards(np.array([1.0, 0.0, 0.5], np.float32), np.array([0.0, 1.0, 1.0]), 0.75)
    # (r - lambda * cost) / (1 + lambda)
    assert np.allclose(r, [1.0 / 1.75, -0.75 / 1.75, -0.25 / 1.75]) and r.dtype == np.float32

    def make() -> gym.Env:
        return gym.make("ABoCD-PointTiles-v0", **training_env_kwargs("lagrangian", None))

    raw, wrapped = DummyVecEnv([make] * 2), CostPenalty(DummyVecEnv([make] * 2), Multiplier())
    raw.seed(3)
    wrapped.seed(3)
    raw.reset()
    wrapped.reset()
    wrapped.multiplier.value = 2.5
    costs = 0.0
    rng = np.random.default_rng(0)
    for _ in range(60):
        actions = rng.integers(4, size=2)
        _, r_raw, _, _ = raw.step(actions)
        _, r_pen, _, infos = wrapped.step(actions)
        cost = np.array([info["cost"] for info in infos])
        costs += cost.sum()
        assert r_pen.tolist() == ((r_raw - 2.5 * cost) / 3.5).astype(np.float32).tolist()
        assert [i["unpenalised_reward"] for i in infos] == r_raw.tolist()
    assert costs > 0


def test_the_lagrangian_config_differs_from_framestacks() -> None:
    kw = training_env_kwargs("lagrangian", None)
    assert kw == {"terminate_on_violation": False, "violation_penalty": 0.0}
    lag = training_config("ABoCD-PointTiles-v0", "lagrangian", 10_000, 0, kw)
    fs = training_config("ABoCD-PointTiles-v0", "framestack", 10_000, 0, kw)
    assert lag["lagrangian"] == LagrangianSettings().to_dict() and "lagrangian" not in fs
    assert {k: v for k, v in lag.items() if k not in ("policy", "lagrangian")} == {
        k: v for k, v in fs.items() if k != "policy"
    }
    assert config_hash(lag) != config_hash(fs)
    other = training_config(
        "ABoCD-PointTiles-v0", "lagrangian", 10_000, 0, kw, lagrangian=LagrangianSettings(0.5)
    )
    assert config_hash(other) != config_hash(lag)
    with pytest.raises(ValueError, match="lagrangian"):
        training_config("ABoCD-PointTiles-v0", "mlp", 10_000, 0, lagrangian=LagrangianSettings())


def test_a_smoke_run_trains_and_logs_the_multiplier(tmp_path) -> None:
    from baselines.agents.ppo import read_training_log, train_ppo

    settings = LagrangianSettings(multiplier_lr=0.1)
    kw = training_env_kwargs("lagrangian", None)
    res = train_ppo(
        "ABoCD-PointTiles-v0", "lagrangian", 1024, 0, tmp_path, kw, False, lagrangian=settings
    )
    for name in ("model.zip", "config.json", "training_log.csv", LAGRANGIAN_LOG):
        assert (tmp_path / name).exists(), name
    assert res.config["lagrangian"] == settings.to_dict()
    with (tmp_path / LAGRANGIAN_LOG).open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 1  # 1,024 steps: one rollout of 4 x 256, 8 episodes of 100 steps
    episodes = read_training_log(tmp_path / "training_log.csv")
    assert int(rows[0]["episodes"]) == len(episodes["cost"]) == 8
    mean_cost = float(np.mean(episodes["cost"]))
    assert mean_cost > 0  # the untrained policy violates
    assert float(rows[0]["mean_episode_cost"]) == pytest.approx(mean_cost)
    expected = 1.0 + 0.1 * (mean_cost - settings.cost_limit)
    assert float(rows[0]["multiplier"]) == pytest.approx(expected, abs=1e-6)
    # the training log keeps the task reward: accepting visits only (violation_penalty 0)
    assert np.all(episodes["return"] >= 0)
    again = train_ppo(
        "ABoCD-PointTiles-v0", "lagrangian", 1024, 0, tmp_path, kw, False, lagrangian=settings
    )
    assert again.cached
