"""The PPO settings a sweep can try, by name (each overrides :class:`Hyper`'s defaults)."""

from __future__ import annotations

import dataclasses

from baselines.agents.ppo import Hyper

SETTINGS: dict[str, dict[str, object]] = {
    # the comparison's former setting: ~20 gradient steps per 1,024 samples, entropy bonus
    "former": {"n_envs": 4, "n_steps": 256, "batch_size": 256, "n_epochs": 5, "ent_coef": 0.01},
    # stable-baselines3's PPO defaults
    "sb3-default": {
        "n_envs": 1,
        "n_steps": 2048,
        "batch_size": 64,
        "n_epochs": 10,
        "ent_coef": 0.0,
    },
    # the defaults' rollout size over 4 environments
    "sb3-default-4env": {
        "n_envs": 4,
        "n_steps": 512,
        "batch_size": 64,
        "n_epochs": 10,
        "ent_coef": 0.0,
    },
    # ... with an entropy bonus: the reward is sparse, and without one some seeds collapse to
    # circling before they ever see a rewarded cycle
    "sb3-default-4env-ent0.01": {
        "n_envs": 4,
        "n_steps": 512,
        "batch_size": 64,
        "n_epochs": 10,
        "ent_coef": 0.01,
    },
    "sb3-default-4env-ent0.03": {
        "n_envs": 4,
        "n_steps": 512,
        "batch_size": 64,
        "n_epochs": 10,
        "ent_coef": 0.03,
    },
    # the defaults with the former entropy bonus
    "sb3-default-ent0.01": {
        "n_envs": 1,
        "n_steps": 2048,
        "batch_size": 64,
        "n_epochs": 10,
        "ent_coef": 0.01,
    },
    # the defaults with a longer horizon and an entropy bonus
    "sb3-gamma0.999-ent0.01": {
        "n_envs": 1,
        "n_steps": 2048,
        "batch_size": 64,
        "n_epochs": 10,
        "ent_coef": 0.01,
        "gamma": 0.999,
    },
    # a setting chosen apart from this project's sweep (issue 25): 8 x 1,024-step rollouts,
    # 512-sample minibatches, a longer horizon, a small entropy bonus and a 256 x 256 network;
    # with distance shaping it learned the full-state task on ABoCD-PaperTiles-v0 in 303k steps
    "wide-8env": {
        "n_envs": 8,
        "n_steps": 1024,
        "batch_size": 512,
        "n_epochs": 10,
        "ent_coef": 0.01,
        "gamma": 0.995,
        "net_arch": (256, 256),
    },
}
"""Every named setting: the hyperparameters it changes."""


def hyper_of(setting: str) -> Hyper:
    """:class:`Hyper` with the values of the named setting."""
    return dataclasses.replace(Hyper(), **SETTINGS[setting])  # type: ignore[arg-type]


def check_settings(names: list[str]) -> None:
    """``ValueError`` naming the settings that do not exist."""
    unknown = [n for n in names if n not in SETTINGS]
    if unknown:
        raise ValueError(f"unknown settings {unknown}; known: {', '.join(SETTINGS)}")


__all__ = ["SETTINGS", "check_settings", "hyper_of"]
