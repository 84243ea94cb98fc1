"""Smoke training of every PPO variant (a few hundred steps each)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from baselines.agents.ppo import (
    LOG_FIELDS,
    UntrustedModelError,
    load_learned,
    read_training_log,
    train_ppo,
)
from baselines.evaluation.harness import evaluate

SMALL = "ABoCD-PointTiles-v0"


@pytest.mark.parametrize(
    "policy",
    ["mlp", "framestack", "lstm", "privileged", "fullstate", "shielded", "shielded-mlp", "belief"],
)
def test_smoke_training(policy: str, tmp_path: Path) -> None:
    out = tmp_path / policy
    r = train_ppo(SMALL, policy, 256, seed=0, out_dir=out, progress=False)
    assert not r.cached
    for name in ("model.zip", "config.json", "training_log.csv", "training_summary.json"):
        assert (out / name).exists(), name
    assert r.summary.timesteps >= 256
    log = read_training_log(out / "training_log.csv")
    assert set(log) == set(LOG_FIELDS)
    if len(log["timesteps"]):
        assert (log["cum_violation_steps"] == log["violation_steps"].cumsum()).all()
        assert r.summary.violation_steps == int(log["violation_steps"].sum())
    with pytest.raises(UntrustedModelError, match="unpickles"):
        load_learned(out)
    pol = load_learned(out, trust=True)
    assert pol.policy == policy
    m = evaluate(pol, SMALL, episodes=2, seed=0)
    assert m.episodes == 2 and m.mean_length > 0
    again = train_ppo(SMALL, policy, 256, seed=0, out_dir=out, progress=False)
    assert again.cached
    other = train_ppo(SMALL, policy, 256, seed=1, out_dir=out, progress=False)
    assert not other.cached  # another seed is another configuration


def test_unknown_policy(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unknown PPO policy"):
        train_ppo(SMALL, "transformer", 256, seed=0, out_dir=tmp_path, progress=False)


def test_variants_and_hyperparameters() -> None:
    """One setting per algorithm: every PPO variant gets the same hyperparameters; the privileged
    views are labelled; '+shaping' adds the distance shaping to the training environment only."""
    from baselines.agents.ppo import (
        PRIVILEGED,
        default_hyper,
        env_wrapper,
        split_variant,
        training_env_kwargs,
    )

    ppo = [default_hyper(p) for p in ("mlp", "framestack", "shielded", "fullstate")]
    assert all(h == ppo[0] for h in ppo)
    assert (ppo[0].batch_size, ppo[0].n_epochs, ppo[0].ent_coef) == (64, 10, 0.03)
    assert default_hyper("lstm").ent_coef == 0.03  # one entropy bonus for every variant
    assert {"fullstate", "privileged"} == set(PRIVILEGED)
    assert split_variant("mlp+shaping") == ("mlp", True)
    assert training_env_kwargs("mlp+shaping", {"epsilon": 0.1}) == {
        "epsilon": 0.1,
        "distance_shaping": 1.0,
    }
    assert training_env_kwargs("mlp", None) == {}
    with pytest.raises(ValueError, match="unknown PPO policy"):
        split_variant("dqn+shaping")
    import gymnasium as gym

    env = env_wrapper("fullstate")(gym.make(SMALL))
    obs, _ = env.reset(seed=0)
    assert np.allclose(obs[:2], env.unwrapped.state[:2])  # it sees the true position


def test_shielded_training_never_violates(tmp_path: Path) -> None:
    """MaskablePPO inside the shield: no violation in training (a few episodes of a random
    start policy) nor in evaluation, deterministic or sampled."""
    r = train_ppo(SMALL, "shielded", 1024, seed=0, out_dir=tmp_path, progress=False)
    assert r.summary.episodes >= 1 and r.summary.violation_steps == 0
    pol = load_learned(tmp_path, trust=True)
    for det in (True, False):
        m = evaluate(pol, SMALL, episodes=3, seed=0, deterministic=det)
        assert m.violations == 0
