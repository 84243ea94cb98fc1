"""A trained PPO model as a policy the evaluation harness can run."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from baselines.agents.ppo.hyper import Hyper
from baselines.agents.ppo.observations import env_wrapper
from baselines.agents.ppo.variants import MASKED, PRIVILEGED


class LearnedPolicy:
    """A trained SB3 model with the observation wrapper of its variant (the harness applies
    ``env_wrapper``); a shielded model samples only the inputs its shield allows. The harness
    calls :meth:`seed_sampling` before each episode of a sampled evaluation."""

    def __init__(self, model: Any, policy: str, config: dict[str, Any] | None = None) -> None:
        self.model = model
        self.policy = policy
        self.config = config or {}
        self._wrap = env_wrapper(policy, Hyper.from_config(self.config))
        self.env_wrapper = self._wrap_and_find if policy in MASKED else self._wrap
        self._shield: Any = None
        self.privileged = policy in PRIVILEGED
        self.name = f"ppo-{policy}"

    def _wrap_and_find(self, env: gym.Env) -> gym.Env:
        """The variant's view of ``env``; keeps the shield so that predict reads its mask."""
        from baselines.agents.shield import find_shield

        assert self._wrap is not None
        wrapped = self._wrap(env)
        self._shield = find_shield(wrapped)
        return wrapped

    def seed_sampling(self, seed: int) -> None:
        """Seed the sampling of actions from ``seed`` (an episode's seed): SB3 draws sampled
        actions from torch's default generators, so this seeds them (``torch.manual_seed``,
        every device). Deterministic actions draw nothing and are not affected."""
        import torch

        torch.manual_seed(seed)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """The model's action (and recurrent state), as ``BaseAlgorithm.predict`` gives it."""
        if self._shield is not None:  # MaskablePPO: sample only what the shield allows
            return self.model.predict(
                observation,
                deterministic=deterministic,
                action_masks=self._shield.action_masks(),
            )
        return self.model.predict(
            observation, state=state, episode_start=episode_start, deterministic=deterministic
        )
