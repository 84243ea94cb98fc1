"""A study's plan: one run per (row, training seed) of an environment, and its shards."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from abocd_gym.info import DEFAULT_K_CYCLES
from baselines.evaluation.budgets import Budget


@dataclass(frozen=True)
class Run:
    """One planned run of a study: a row (``certified``, ``ppo-<variant>``, ``random``) and a
    training seed (``None`` for the rows without training)."""

    env_id: str
    kind: str  # "certified" | "learned" | "random" | "shielded-random"
    variant: str | None
    seed: int | None

    @property
    def row(self) -> str:
        return self.kind if self.kind != "learned" else f"ppo-{self.variant}"

    @property
    def name(self) -> str:
        return self.row if self.seed is None else f"{self.row}-seed{self.seed}"

    def record_path(self, root: Path) -> Path:
        return Path(root) / self.env_id / f"{self.name}.json"


@dataclass(frozen=True)
class StudySettings:
    """What every run of a study shares besides its row and seed."""

    budget: Budget
    eval_seed: int = 10_000
    k_cycles: int = DEFAULT_K_CYCLES
    env_kwargs: tuple[tuple[str, Any], ...] = ()

    @classmethod
    def of(
        cls,
        budget: Budget,
        eval_seed: int = 10_000,
        k_cycles: int = DEFAULT_K_CYCLES,
        env_kwargs: dict[str, Any] | None = None,
    ) -> StudySettings:
        """The settings with ``env_kwargs`` as a dictionary."""
        return cls(budget, eval_seed, k_cycles, tuple(sorted((env_kwargs or {}).items())))

    @property
    def kwargs(self) -> dict[str, Any]:
        return dict(self.env_kwargs)


def plan_runs(env_id: str, budget: Budget) -> list[Run]:
    """Every run of the study of ``env_id``: the certified controller and the random policy
    first, then the learned variants seed by seed (all variants of seed 0, then of seed 1, ...)
    so that a study stopped early has every row measured on its first seeds. A budget with a
    shielded variant adds the random policy inside the shield (that row's ablation) last."""
    runs = [Run(env_id, "certified", None, None), Run(env_id, "random", None, None)]
    for seed in budget.seeds:
        runs += [Run(env_id, "learned", v, seed) for v in budget.policies]
    if budget.shielded:
        runs.append(Run(env_id, "shielded-random", None, None))
    return runs


def parse_shard(text: str | None) -> tuple[int, int]:
    """``"i/n"`` -> ``(i, n)`` with ``0 <= i < n`` (``None`` -> ``(0, 1)``)."""
    if text is None:
        return 0, 1
    try:
        i, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise ValueError(f"--shard must be i/n with integers, e.g. 0/2; got {text!r}") from None
    if n < 1 or not 0 <= i < n:
        raise ValueError(f"--shard {text}: need n >= 1 and 0 <= i < n")
    return i, n


def shard(runs: list[Run], index: int, count: int) -> list[Run]:
    """Every ``count``-th run of ``runs``, starting at ``index``."""
    return [r for k, r in enumerate(runs) if k % count == index]


__all__ = ["Run", "StudySettings", "parse_shard", "plan_runs", "shard"]
