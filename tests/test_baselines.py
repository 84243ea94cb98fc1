"""Smoke training of every PPO variant (a few hundred steps each)."""

from __future__ import annotations

from pathlib import Path

import pytest

from baselines.harness import evaluate
from baselines.ppo import (
    LOG_FIELDS,
    UntrustedModelError,
    load_learned,
    read_training_log,
    train_ppo,
)

SMALL = "ABoCD-PointTiles-v0"


@pytest.mark.parametrize("policy", ["mlp", "framestack", "lstm", "privileged"])
def test_smoke_training(policy: str, tmp_path: Path) -> None:
    out = tmp_path / policy
    r = train_ppo(SMALL, policy, 256, seed=0, out_dir=out, progress=False)
    assert not r.cached
    for name in ("model.zip", "config.json", "training_log.csv", "training_summary.json"):
        assert (out / name).exists(), name
    assert r.summary["timesteps"] >= 256
    log = read_training_log(out / "training_log.csv")
    assert set(log) == set(LOG_FIELDS)
    if len(log["timesteps"]):
        assert (log["cum_violation_steps"] == log["violation_steps"].cumsum()).all()
        assert r.summary["violation_steps"] == int(log["violation_steps"].sum())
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
