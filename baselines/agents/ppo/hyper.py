"""Hyperparameters: one setting per algorithm, used unchanged for every variant at a budget."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from baselines.agents.ppo.variants import check_policy


@dataclass(frozen=True)
class Hyper:
    """Hyperparameters of one PPO variant; the defaults are the setting chosen by the sweep in
    ``docs/ppo_sweep.json`` (``sb3-default-4env-ent0.03``): stable-baselines3's PPO defaults
    (batch 64, 10 epochs, 2,048 samples per rollout) with the rollout spread over 4
    environments and an entropy bonus of 0.03 (without one, half of the full-state runs
    collapsed to circling before they saw a rewarded cycle)."""

    n_envs: int = 4
    n_steps: int = 512
    batch_size: int = 64
    n_epochs: int = 10
    learning_rate: float = 3e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    ent_coef: float = 0.03
    net_arch: tuple[int, ...] = (64, 64)
    n_stack: int = 8
    lstm_hidden: int = 64

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (tuples as lists), as it is hashed into a run's configuration."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}

    @classmethod
    def from_config(cls, config: dict[str, Any]) -> Hyper:
        """The setting a run's ``config.json`` records (defaults for what it does not name;
        keys this class does not know are ignored)."""
        saved = dict(config.get("hyper", {}))
        if "net_arch" in saved:
            saved["net_arch"] = tuple(saved["net_arch"])
        known = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in saved.items() if k in known})


def default_hyper(policy: str, timesteps: int | None = None) -> Hyper:
    """The hyperparameters used for ``policy``; tiny runs get short rollouts.

    PPO (and MaskablePPO) use :class:`Hyper`'s defaults. RecurrentPPO (not swept) uses
    sb3-contrib's ``n_steps`` 128 on 4 environments, one full-rollout minibatch of 512 and 4
    epochs: sb3-contrib's batch 128 x 10 epochs ran 7x slower on this machine.
    """
    check_policy(policy)
    h = Hyper(n_envs=4, n_steps=128, batch_size=512, n_epochs=4) if policy == "lstm" else Hyper()
    return fit_rollout(h, timesteps)


def fit_rollout(hyper: Hyper, timesteps: int | None) -> Hyper:
    """``hyper``, or for a run shorter than one rollout (a smoke run) one short rollout."""
    if timesteps is not None and timesteps < hyper.n_envs * hyper.n_steps:
        n_steps = max(16, timesteps // hyper.n_envs)
        return dataclasses.replace(hyper, n_steps=n_steps, batch_size=n_steps * hyper.n_envs)
    return hyper
