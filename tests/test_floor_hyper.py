"""The PPO setting of each floor: the default everywhere but on the floors named in
``FLOOR_SETTINGS``, where the study, the comparison and their digests all use the named one."""

from __future__ import annotations

import pytest

from baselines.agents.ppo import POLICIES, default_hyper, training_config, training_env_kwargs
from baselines.common.digests import config_hash
from baselines.evaluation.budgets import get_budget
from baselines.evaluation.floor_hyper import FLOOR_SETTINGS, OWN_SETTING, floor_hyper
from baselines.evaluation.study import Run, StudySettings, run_config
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
    tkw = training_env_kwargs("belief+shaping", {})
    wide = training_config(PAPER, "belief", 300_000, 2, tkw, floor_hyper(PAPER, "belief"))
    default = training_config(PAPER, "belief", 300_000, 2, tkw)
    assert run_config(run, s)["training"] == config_hash(wide) != config_hash(default)
