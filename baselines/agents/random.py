"""The uniformly random policy: the floor every learned and certified row is compared with."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


class EpisodeSeeded:
    """A policy whose random numbers restart from ``[seed, episode seed]`` at every episode, so
    that its episodes repeat exactly whatever ran before them."""

    def __init__(self, seed: int = 0) -> None:
        self._seed = seed
        self._rng = np.random.default_rng(seed)

    def seed_episode(self, seed: int) -> None:
        """Called by the harness before each episode with the episode's reset seed."""
        self._rng = np.random.default_rng([self._seed, seed])


class RandomPolicy(EpisodeSeeded):
    """Uniformly random actions; reseeded at each episode start so runs repeat exactly."""

    def __init__(self, action_space: gym.spaces.Space, seed: int = 0) -> None:
        super().__init__(seed)
        self.action_space = action_space
        self.name = "random"

    @classmethod
    def for_env(
        cls, env_id: str, env_kwargs: dict[str, Any] | None = None, seed: int = 0
    ) -> RandomPolicy:
        """The random policy over the action space of ``gym.make(env_id, **env_kwargs)``."""
        import abocd_gym  # noqa: F401  (registers the environments)

        env = gym.make(env_id, **(env_kwargs or {}))
        try:
            return cls(env.action_space, seed=seed)
        finally:
            env.close()

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """A uniformly random action (``deterministic`` is ignored); ``state`` passes through."""
        space = self.action_space
        if isinstance(space, gym.spaces.Discrete):
            return int(space.start + self._rng.integers(space.n)), state
        if isinstance(space, gym.spaces.Box):
            return self._rng.uniform(space.low, space.high).astype(space.dtype), state
        raise ValueError(f"RandomPolicy does not support the action space {space}")
