"""PPO-Lagrangian (the ``lagrangian`` variant): PPO on a reward penalised by a learned multiplier.

The constrained problem is ``max E[return]`` subject to ``E[episode cost] <= cost_limit``, with
the cost of the Safety-Gymnasium convention: ``info["cost"]`` is 1.0 on every violating step.
Its Lagrangian relaxation ``max_pi min_{lambda >= 0} E[return] - lambda (E[cost] - limit)`` is
solved as in Ray, Achiam and Amodei (2019), "Benchmarking Safe Exploration in Deep
Reinforcement Learning": the policy takes PPO steps on the penalised reward, the multiplier a
projected gradient step on the constraint after every rollout.

- The reward: a VecEnv wrapper (:class:`baselines.agents.ppo.cost_penalty.CostPenalty`)
  replaces each step's reward ``r`` by :func:`penalised_rewards`,
  ``(r - lambda * cost) / (1 + lambda)``, with ``lambda`` read from a shared
  :class:`Multiplier` (the division keeps the reward's scale as ``lambda`` grows, as Ray et
  al.'s implementation does with the advantages); the task reward is kept in
  ``info["unpenalised_reward"]`` (the training log's ``return`` column reads it).
- The multiplier: after every rollout a callback
  (:class:`baselines.agents.ppo.callbacks.LagrangianCallback`) updates
  ``lambda <- max(0, lambda + multiplier_lr * (mean cost - cost_limit))`` over the episodes that
  finished in that rollout (none finished: no update), and writes a row of
  ``lagrangian_log.csv`` (:data:`LAGRANGIAN_LOG_FIELDS`). The rewards of a rollout are
  penalised with the ``lambda`` in force while it was collected, so the update acts from the
  next rollout on (stable-baselines3 computes the advantages before the rollout-end callback).
- The environment: the cost mode, ``terminate_on_violation=False, violation_penalty=0``
  (:data:`baselines.agents.ppo.variants.COST_MODE`, added by ``training_env_kwargs``): a
  violation costs, the robot bumps and turns (:mod:`abocd_gym.cost_mode`) and the episode goes
  on, and the multiplier is the only price of a violation. Evaluation uses the terminating
  environment as for every variant. The observation is the ``framestack`` variant's history of
  colours and actions, and the algorithm plain PPO with the shared hyperparameters.

Settings (:class:`LagrangianSettings`): ``cost_limit`` 1 per episode, the Safety-Gymnasium
practice of a positive budget. The first setting, limit 0 (the task allows no violation) without
the division, let the multiplier only rise: 101.5 after 150,000 steps on ``ABoCD-Tiles-v0``,
the task reward swamped, 0 of 50 episodes satisfied and 52 % violating. With a positive limit
the multiplier can settle; the referee still fails every episode with a violation, so the row
is read against that. ``initial_multiplier`` 1.0 prices a violation as the terminating
environments' ``violation_penalty`` (-1) does; ``multiplier_lr`` 0.05 per unit of episode cost
is the penalty learning rate of Ray et al.'s PPO-Lagrangian. The settings are hashed into the
training configuration of this variant only (``config.training_config``), so every other
variant's configuration hash is unchanged.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

LAGRANGIAN_LOG = "lagrangian_log.csv"
"""The per-rollout log of the multiplier, in the training run's directory."""
LAGRANGIAN_LOG_FIELDS = ("timesteps", "episodes", "mean_episode_cost", "multiplier")
"""Its columns: the run's steps after the rollout, the episodes that finished in it, their mean
cost, and the multiplier after the update."""


@dataclass(frozen=True)
class LagrangianSettings:
    """The multiplier's settings (module docstring: why these values)."""

    cost_limit: float = 1.0
    """The allowed expected cost per episode."""
    multiplier_lr: float = 0.05
    """The step size of the multiplier's update per unit of episode cost over the limit."""
    initial_multiplier: float = 1.0

    def __post_init__(self) -> None:
        if not (self.cost_limit >= 0 and self.multiplier_lr > 0 and self.initial_multiplier >= 0):
            raise ValueError(f"invalid Lagrangian settings: {self}")

    def to_dict(self) -> dict[str, Any]:
        """The JSON form, as it is hashed into the training configuration."""
        return dataclasses.asdict(self)

    @classmethod
    def from_config(cls, config: dict[str, Any]) -> LagrangianSettings:
        """The settings a run's ``config.json`` records (defaults where it has none)."""
        return cls(**config.get("lagrangian", {}))


class Multiplier:
    """The Lagrange multiplier, shared by the reward wrapper (reads) and the callback (updates)."""

    def __init__(self, settings: LagrangianSettings | None = None) -> None:
        self.settings = settings or LagrangianSettings()
        self.value = float(self.settings.initial_multiplier)

    def update(self, episode_costs: Sequence[float]) -> float:
        """``lambda <- max(0, lambda + lr * (mean(episode_costs) - cost_limit))``; no change
        without episodes. Returns the new value."""
        if len(episode_costs) > 0:
            s = self.settings
            step = s.multiplier_lr * (float(np.mean(episode_costs)) - s.cost_limit)
            self.value = max(0.0, self.value + step)
        return self.value


def penalised_rewards(rewards: np.ndarray, costs: np.ndarray, multiplier: float) -> np.ndarray:
    """``(rewards - multiplier * costs) / (1 + multiplier)`` (float32, as a VecEnv returns
    rewards)."""
    lam = float(multiplier)
    out = np.asarray(rewards, dtype=np.float64) - lam * np.asarray(costs, float)
    return (out / (1.0 + lam)).astype(np.float32)
