"""A study record's digest: the hash of everything that defines a run's result.

The training configuration (with the environment code's digest), the evaluation settings, the
harness id, and the shield id or the synthesis configuration where used. A record whose digest
differs from the one the current code and settings give is stale.
"""

from __future__ import annotations

from typing import Any

from baselines.agents.certified import _certified_config
from baselines.agents.ppo import SHIELDED, split_variant, training_config, training_env_kwargs
from baselines.common.digests import config_hash
from baselines.evaluation.behaviour_ids import SHIELD_ID
from baselines.evaluation.eval_cache import harness_digest
from baselines.evaluation.floor_hyper import floor_hyper
from baselines.evaluation.study.plan import Run, StudySettings
from baselines.evaluation.study.records import RECORD_SCHEMA


def eval_settings(s: StudySettings) -> dict[str, Any]:
    """The evaluation settings as records and digests write them."""
    return {
        "episodes": s.budget.episodes,
        "eval_seed": s.eval_seed,
        "k_cycles": s.k_cycles,
        "env_kwargs": s.kwargs,
    }


def run_config(run: Run, s: StudySettings) -> dict[str, Any]:
    """Everything that defines a run's result; its hash is the record's ``digest``."""
    cfg: dict[str, Any] = {
        "schema": RECORD_SCHEMA,
        "env_id": run.env_id,
        "row": run.row,
        "seed": run.seed,
        "eval": eval_settings(s),
        "harness": harness_digest(),
    }
    if run.kind == "learned":
        assert run.variant is not None and run.seed is not None
        policy, _ = split_variant(run.variant)
        hyper = floor_hyper(run.env_id, policy, s.budget.timesteps)
        tkw = training_env_kwargs(run.variant, s.kwargs, hyper.gamma)
        tc = training_config(
            run.env_id, policy, s.budget.timesteps, run.seed, tkw, hyper, k_cycles=s.k_cycles
        )
        cfg["training"] = config_hash(tc)
        if policy in SHIELDED:
            cfg["shield"] = SHIELD_ID
    elif run.kind == "shielded-random":
        cfg["shield"] = SHIELD_ID
    elif run.kind == "certified":
        cfg["synthesis"] = config_hash(
            _certified_config(run.env_id, s.kwargs, s.budget.synthesis_timeout_s)
        )
    return cfg


def run_digest(run: Run, s: StudySettings) -> str:
    """The hash of :func:`run_config`."""
    return config_hash(run_config(run, s))


__all__ = ["eval_settings", "run_config", "run_digest"]
