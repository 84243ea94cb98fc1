"""A training run's configuration: everything that defines it, hashed to key the cache."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from abocd_gym.fingerprint import env_fingerprint
from abocd_gym.info import DEFAULT_K_CYCLES
from baselines.agents.ppo.hyper import Hyper, default_hyper
from baselines.agents.ppo.lagrangian import LagrangianSettings
from baselines.agents.ppo.variants import PRIVILEGED


def training_config(
    env_id: str,
    policy: str,
    timesteps: int,
    seed: int,
    env_kwargs: dict[str, Any] | None = None,
    hyper: Hyper | None = None,
    k_cycles: int = DEFAULT_K_CYCLES,
    lagrangian: LagrangianSettings | None = None,
) -> dict[str, Any]:
    """Everything that defines a training run; its ``config_hash`` keys the cache and study
    records hash it, so its keys and values never change for the same run. Only the
    ``lagrangian`` variant has a ``lagrangian`` entry (its multiplier's settings, the defaults
    unless ``lagrangian`` is given); ``lagrangian`` for another variant is a ``ValueError``."""
    hyper = hyper or default_hyper(policy, timesteps)
    if lagrangian is not None and policy != "lagrangian":
        raise ValueError(f"Lagrangian settings are for the lagrangian variant, not {policy!r}")
    config = {
        "env_id": env_id,
        "policy": policy,
        "privileged": policy in PRIVILEGED,
        "timesteps": int(timesteps),
        "seed": int(seed),
        "env_kwargs": env_kwargs or {},
        "hyper": hyper.to_dict(),
        "k_cycles": int(k_cycles),
        # what the environment does (abocd_gym.fingerprint), not the package's source: an edit
        # elsewhere in abocd_gym keeps trained policies and study records valid
        "env_fingerprint": env_fingerprint(env_id, env_kwargs or {}),
    }
    if policy == "lagrangian":
        config["lagrangian"] = (lagrangian or LagrangianSettings()).to_dict()
    if policy == "belief":  # the observation is this project's encoding: name its version
        from baselines.agents.belief import BELIEF_ENCODING

        config["observation"] = BELIEF_ENCODING
    return config


def library_versions() -> dict[str, str]:
    """The versions of the learning libraries (recorded in ``config.json``, not hashed)."""
    import sb3_contrib
    import stable_baselines3
    import torch

    return {
        "stable_baselines3": stable_baselines3.__version__,
        "sb3_contrib": sb3_contrib.__version__,
        "torch": torch.__version__,
        "gymnasium": gym.__version__,
    }
