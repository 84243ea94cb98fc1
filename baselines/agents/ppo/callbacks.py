"""The stable-baselines3 callbacks of a training run: the training log, the checkpoints and the
multiplier update of PPO-Lagrangian (:mod:`baselines.agents.ppo.lagrangian`).

Importing this module imports stable-baselines3; :func:`baselines.agents.ppo.train.train_ppo`
does so only when it trains.
"""

from __future__ import annotations

import csv
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

from baselines.agents.ppo.lagrangian import LAGRANGIAN_LOG, LAGRANGIAN_LOG_FIELDS, Multiplier
from baselines.agents.ppo.training_log import LOG_FIELDS, EpisodeAccounting, TrainingEpisode


class TrainingLogCallback(BaseCallback):
    """Writes every finished training episode, with its violations, to ``training_log.csv``;
    ``hook(timesteps)`` is called after every rollout (for a progress display elsewhere). The
    ``return`` column is of the task reward (``info["unpenalised_reward"]`` where a wrapper
    penalised the reward the learner sees)."""

    def __init__(self, out: Path, k_cycles: int, hook: Callable[[int], None] | None = None) -> None:
        super().__init__()
        self.episodes: list[TrainingEpisode] = []
        self._out = out
        self._k_cycles = k_cycles
        self._hook = hook
        self._t0 = time.perf_counter()
        self._accounting: EpisodeAccounting | None = None
        self._file: IO[str] | None = None
        self._writer: Any = None

    def _on_training_start(self) -> None:
        n_envs = self.training_env.num_envs
        self._accounting = EpisodeAccounting(n_envs, self._k_cycles, self._t0)
        self._file = (self._out / "training_log.csv").open("w", newline="")
        self._writer = csv.DictWriter(self._file, fieldnames=LOG_FIELDS)
        self._writer.writeheader()

    def _on_step(self) -> bool:
        assert self._accounting is not None
        loc = self.locals
        infos = loc["infos"]
        rewards = [
            info.get("unpenalised_reward", r) for r, info in zip(loc["rewards"], infos, strict=True)
        ]
        for episode in self._accounting.step(self.num_timesteps, rewards, loc["dones"], infos):
            self.episodes.append(episode)
            self._writer.writerow(episode.to_row())
        return True

    def _on_rollout_end(self) -> None:
        assert self._file is not None
        self._file.flush()
        if self._hook is not None:
            self._hook(self.num_timesteps)

    def _on_training_end(self) -> None:
        assert self._file is not None
        self._file.close()


class LagrangianCallback(BaseCallback):
    """After every rollout, updates ``multiplier`` on the mean cost of the episodes that
    finished in it (as ``log``, the run's :class:`TrainingLogCallback`, accounted them; it must
    come first in the callback list) and writes a row of ``lagrangian_log.csv`` (also
    ``lagrangian/*`` in the stable-baselines3 logger)."""

    def __init__(self, out: Path, multiplier: Multiplier, log: TrainingLogCallback) -> None:
        super().__init__()
        self.multiplier = multiplier
        self.rows: list[dict[str, Any]] = []
        self._path = out / LAGRANGIAN_LOG
        self._log = log
        self._seen = 0

    def _on_training_start(self) -> None:
        with self._path.open("w", newline="") as f:
            csv.DictWriter(f, fieldnames=LAGRANGIAN_LOG_FIELDS).writeheader()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        costs = [e.cost for e in self._log.episodes[self._seen :]]
        self._seen = len(self._log.episodes)
        value = self.multiplier.update(costs)
        row = {
            "timesteps": int(self.num_timesteps),
            "episodes": len(costs),
            "mean_episode_cost": round(float(np.mean(costs)), 6) if costs else "",
            "multiplier": round(value, 6),
        }
        self.rows.append(row)
        with self._path.open("a", newline="") as f:
            csv.DictWriter(f, fieldnames=LAGRANGIAN_LOG_FIELDS).writerow(row)
        self.logger.record("lagrangian/multiplier", value)
        if costs:
            self.logger.record("lagrangian/mean_episode_cost", row["mean_episode_cost"])


def checkpoints(out: Path, every: int, n_envs: int) -> CheckpointCallback:
    """Save the model to ``out/checkpoints`` every ``every`` environment steps (about)."""
    return CheckpointCallback(
        save_freq=max(every // n_envs, 1),
        save_path=str(out / "checkpoints"),
        name_prefix="model",
    )
