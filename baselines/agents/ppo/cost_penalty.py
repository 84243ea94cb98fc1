"""The reward of PPO-Lagrangian: a VecEnv wrapper that charges the multiplier for each cost
(:mod:`baselines.agents.ppo.lagrangian`).

Importing this module imports stable-baselines3; :func:`baselines.agents.ppo.train.train_ppo`
does so only when it trains the ``lagrangian`` variant.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from abocd_gym.info import step_cost
from baselines.agents.ppo.lagrangian import Multiplier, penalised_rewards


class CostPenalty(VecEnvWrapper):
    """Replaces each reward ``r`` by ``r - lambda * info["cost"]`` with ``lambda`` the current
    value of ``multiplier``; ``info["unpenalised_reward"]`` keeps ``r``."""

    def __init__(self, venv: VecEnv, multiplier: Multiplier) -> None:
        super().__init__(venv)
        self.multiplier = multiplier

    def reset(self) -> Any:
        return self.venv.reset()

    def step_wait(self) -> tuple[Any, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        obs, rewards, dones, infos = self.venv.step_wait()
        costs = np.array([step_cost(info) for info in infos], dtype=float)
        for info, r in zip(infos, rewards, strict=True):
            info["unpenalised_reward"] = float(r)
        return obs, penalised_rewards(rewards, costs, self.multiplier.value), dones, infos
