"""Uniformly random inputs inside the certified shield: the shield's own share, no learning.

The ``shielded`` PPO rows act inside the certified safety shield, which forbids every input that
could leave the winning region of the safety game. Part of what such a row achieves is the
shield's: inside it, even a policy that learns nothing never violates ``G !obstacle`` and
sometimes completes cycles by chance. :class:`ShieldedRandomPolicy` measures that part: at each
step it draws uniformly among the inputs the shield allows now.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from baselines.agents.random import EpisodeSeeded
from baselines.agents.shield import ShieldWrapper


class ShieldedRandomPolicy(EpisodeSeeded):
    """Uniform over the shield's allowed inputs; reseeded at each episode start.

    ``env_wrapper`` puts the :class:`~baselines.agents.shield.ShieldWrapper` on the evaluation
    environment and keeps it, so that :meth:`predict` reads its mask.
    """

    def __init__(self, seed: int = 0) -> None:
        super().__init__(seed)
        self._shield: ShieldWrapper | None = None
        self.name = "shielded-random"

    def env_wrapper(self, env: gym.Env) -> gym.Env:
        """The shield on the sensor; the policy reads its action mask."""
        self._shield = ShieldWrapper(env)
        return self._shield

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[int, Any]:
        """A uniformly random allowed input (``deterministic`` is ignored)."""
        if self._shield is None:
            raise RuntimeError("ShieldedRandomPolicy acts only in the environment it wrapped")
        allowed = np.flatnonzero(self._shield.action_masks())
        return int(allowed[self._rng.integers(allowed.size)]), state


__all__ = ["ShieldedRandomPolicy"]
