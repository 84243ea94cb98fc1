"""The PPO setting and the study rows of each floor: the defaults everywhere but on the floors
named in ``FLOOR_SETTINGS`` and ``FLOOR_POLICIES``, where the study, the comparison and their
digests all use the floor's own."""

from __future__ import annotations

import pytest

from baselines.agents.ppo import POLICIES, default_hyper, training_config, training_env_kwargs
from baselines.common.digests import config_hash
from baselines.evaluation.budgets import FLOOR_POLICIES, FULL_POLICIES, floor_budget, get_budget
from baselines.evaluation.floor_hyper import FLOOR_SETTINGS, OWN_SETTING, floor_hyper
from baselines.evaluation.study import Run, StudySettings, plan_runs, run_config
from baselines.evaluation.study.campaign import STUDY_ENVS
from baselines.evaluation.sweep.settings import hyper_of

PAPER = "ABoCD-PaperTiles-v0"


@pytest.mark.parametrize("env_id", ["ABoCD-Tiles-v0", "ABoCD-NoisyPosition-v0"])
def test_floors_without_a_setting_keep_the_default(env_id: str) -> None:
    """Their committed records stay valid: the hyperparameters (and so the training hashes)
    are those of ``default_hyper``, smoke-run shortening included."""
    assert env_id not in FLOOR_SETTINGS
    for policy in POLICIES:
        for steps in (None, 512, 300_000):
            assert floor_hyper(env_id, policy, steps) == default_hyper(policy, steps)


def test_paper_tiles_rows_share_one_setting() -> None:
    wide = hyper_of(FLOOR_SETTINGS[PAPER])
    for policy in POLICIES:
        h = floor_hyper(PAPER, policy, 300_000)
        if policy in OWN_SETTING:
            assert h == default_hyper(policy, 300_000)
        else:
            assert h == wide, policy
    assert wide != default_hyper("mlp")
    short = floor_hyper(PAPER, "mlp", 512)  # a smoke run: one short rollout, as elsewhere
    assert short.n_envs * short.n_steps == 512 and short.batch_size == 512
    with pytest.raises(ValueError, match="unknown PPO policy"):
        floor_hyper(PAPER, "dqn")


def test_the_study_digest_hashes_the_floor_setting() -> None:
    s = StudySettings.of(get_budget("full"))
    run = Run(PAPER, "learned", "belief+shaping", 2)
    hyper = floor_hyper(PAPER, "belief")
    tkw = training_env_kwargs("belief+shaping", {}, hyper.gamma)
    assert tkw["shaping_gamma"] == hyper.gamma == 0.995  # the shaping discounts as PPO does
    wide = training_config(PAPER, "belief", 300_000, 2, tkw, hyper)
    default = training_config(PAPER, "belief", 300_000, 2, tkw)
    assert run_config(run, s)["training"] == config_hash(wide) != config_hash(default)
    mismatched = training_env_kwargs("belief+shaping", {})
    assert config_hash(training_config(PAPER, "belief", 300_000, 2, mismatched, hyper)) != (
        config_hash(wide)
    )


def test_the_study_plans_each_floor_with_its_own_rows() -> None:
    full = get_budget("full")
    assert set(STUDY_ENVS) == {"ABoCD-Tiles-v0", "ABoCD-NoisyPosition-v0", PAPER}
    for env_id in STUDY_ENVS:
        b = floor_budget(env_id, full)
        assert b.policies == FLOOR_POLICIES.get(env_id, FULL_POLICIES)
        assert (b.timesteps, b.seeds, b.episodes) == (full.timesteps, full.seeds, full.episodes)
    paper = plan_runs(PAPER, floor_budget(PAPER, full))
    # certified, random, 6 rows x 5 seeds, and random inside the shield (a shielded row)
    assert len(paper) == 33 and paper[-1].kind == "shielded-random"
    assert all(r.variant.endswith("+shaping") for r in paper if r.kind == "learned")
    chosen = get_budget("full", policies=["mlp"])  # rows asked for are kept on every floor
    assert floor_budget(PAPER, chosen) == chosen


def test_train_ppo_command_trains_with_the_floor_setting(tmp_path) -> None:
    """``abocd train-ppo`` on a floor with its own setting trains as the study does there."""
    import json

    import torch

    from abocd.cli import main

    torch.set_num_threads(1)
    out = tmp_path / "run"
    argv = ["train-ppo", PAPER, "--policy", "mlp", "--timesteps", "64", "--out", str(out),
            "--env-kwargs", '{"distance_shaping": 1.0}', "--quiet"]  # fmt: skip
    assert main(argv) == 0
    config = json.loads((out / "config.json").read_text())
    wide = floor_hyper(PAPER, "mlp", 64)
    assert config["hyper"] == wide.to_dict() and config["hyper"]["n_envs"] == 8
    assert config["env_kwargs"] == {"distance_shaping": 1.0, "shaping_gamma": wide.gamma}
