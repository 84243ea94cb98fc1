"""The rows of a comparison table: one policy, evaluated over its training seeds.

:class:`PolicyRow` is what the comparison (``compare.json``'s ``policies``) and the study's
table share; :meth:`PolicyRow.to_dict` gives the row of ``compare.json``, key for key."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from baselines.evaluation.aggregate import aggregate
from baselines.evaluation.metrics import EvalMetrics


@dataclass(frozen=True)
class SeedStats:
    """A policy's evaluation over its training seeds: the means of the metrics, their t
    half-widths over seeds, the Wilson intervals pooled over all episodes, the per-seed range,
    the violating steps and episodes in all, and the harness summary of every seed."""

    metrics: dict[str, float | None]
    ci95: dict[str, float | None]
    pooled_ci95: dict[str, list[float] | None]
    spread: dict[str, list[float] | None]
    violations: int
    episodes: int
    per_seed: list[dict[str, Any]]

    @classmethod
    def of(cls, summaries: Sequence[dict[str, Any]]) -> SeedStats:
        """The statistics of the harness summaries (:meth:`EvalMetrics.summary`), one per
        training seed."""
        agg = aggregate([EvalMetrics.from_summary(s) for s in summaries])
        return cls(
            metrics=agg.mean,
            ci95=agg.ci95,
            pooled_ci95=agg.pooled_ci95,
            spread=agg.spread,
            violations=agg.violations,
            episodes=agg.episodes,
            per_seed=list(summaries),
        )

    @property
    def rates(self) -> list[float]:
        """The satisfaction rate of each training seed."""
        return [float(s["satisfaction_rate"]) for s in self.per_seed]

    def to_dict(self) -> dict[str, Any]:
        return {
            "metrics": self.metrics,
            "ci95": self.ci95,
            "pooled_ci95": self.pooled_ci95,
            "spread": self.spread,
            "violations": self.violations,
            "episodes": self.episodes,
            "per_seed": self.per_seed,
        }


@dataclass(frozen=True)
class TrainingTotals:
    """A learned row's training, summed over its seeds. ``per_seed`` (the training summaries)
    and the totals beside it are ``None`` where a row did not train (or the study does not sum
    them); ``logs`` are the training-log files the comparison's plots read."""

    timesteps_per_seed: int
    seeds: list[int]
    wall_time_s: float | None
    violating_episodes: int
    episodes: int | None = None
    timesteps: int | None = None
    violation_steps: int | None = None
    per_seed: list[dict[str, Any]] | None = None
    logs: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        if self.per_seed is None:
            short: dict[str, Any] = {
                "timesteps_per_seed": self.timesteps_per_seed,
                "seeds": self.seeds,
                "wall_time_s": self.wall_time_s,
                "violating_episodes": self.violating_episodes,
            }
            if self.episodes is not None:
                short["episodes"] = self.episodes
            return {**short, "logs": self.logs}
        return {
            "timesteps": self.timesteps,
            "timesteps_per_seed": self.timesteps_per_seed,
            "wall_time_s": self.wall_time_s,
            "episodes": self.episodes,
            "violation_steps": self.violation_steps,
            "violating_episodes": self.violating_episodes,
            "seeds": self.seeds,
            "per_seed": self.per_seed,
            "logs": self.logs,
        }


@dataclass
class PolicyRow:
    """One policy of a comparison. ``evaluation`` is ``None`` while the policy is not available
    (``reason`` says why); the learned rows carry their sampled-action evaluation
    (``stochastic``) and ``training``, the certified row its ``synthesis`` report; the study's
    rows say how many of their planned seeds are done."""

    kind: str  # "certified" | "learned" | "random"
    privileged: bool
    observation: str
    reason: str | None = None
    evaluation: SeedStats | None = None
    stochastic: SeedStats | None = None
    synthesis: dict[str, Any] | None = None
    shaped: bool | None = None
    hyper: dict[str, Any] | None = None
    training_env_kwargs: dict[str, Any] | None = None
    training: TrainingTotals | None = None
    seeds_planned: int | None = None
    seeds_done: int | None = None
    seeds: list[int] | None = None
    curves: list[dict[str, list[float]]] | None = None

    @property
    def available(self) -> bool:
        return self.evaluation is not None

    @property
    def metrics(self) -> dict[str, float | None]:
        return self.evaluation.metrics if self.evaluation else {}

    @property
    def ci95(self) -> dict[str, float | None]:
        return self.evaluation.ci95 if self.evaluation else {}

    @property
    def violations(self) -> int | None:
        return self.evaluation.violations if self.evaluation else None

    @property
    def episodes(self) -> int:
        return self.evaluation.episodes if self.evaluation else 0

    @property
    def per_seed(self) -> list[dict[str, Any]]:
        return self.evaluation.per_seed if self.evaluation else []

    def to_dict(self) -> dict[str, Any]:
        """The row of ``compare.json`` (see :mod:`baselines.evaluation.compare`)."""
        d: dict[str, Any] = {
            "kind": self.kind,
            "privileged": self.privileged,
            "observation": self.observation,
            "available": self.available,
            "reason": self.reason,
            "metrics": self.metrics,
            "ci95": self.ci95,
            "violations": self.violations,
            "episodes": self.episodes,
            "per_seed": self.per_seed,
        }
        if self.synthesis is not None:
            d["synthesis"] = self.synthesis
        if self.evaluation is not None:
            d["pooled_ci95"] = self.evaluation.pooled_ci95
            d["spread"] = self.evaluation.spread
            if len(self.evaluation.per_seed) == 1:
                d["satisfaction_ci95_episodes"] = self.evaluation.per_seed[0]["satisfaction_ci95"]
        optional = {
            "stochastic": self.stochastic.to_dict() if self.stochastic else None,
            "shaped": self.shaped,
            "hyper": self.hyper,
            "training_env_kwargs": self.training_env_kwargs,
            "training": self.training.to_dict() if self.training else None,
            "seeds_planned": self.seeds_planned,
            "seeds_done": self.seeds_done,
            "seeds": self.seeds,
            "curves": self.curves,
        }
        d.update({k: v for k, v in optional.items() if v is not None})
        return d


@dataclass(frozen=True)
class TableSettings:
    """What every row of a table was measured with."""

    timesteps: int
    seeds: tuple[int, ...]
    episodes: int
    eval_seed: int
    k_cycles: int


class RowTable(Protocol):
    """A comparison's or a study's result, as the table and the plots read it."""

    env_id: str
    settings: TableSettings
    policies: Mapping[str, PolicyRow]


__all__ = ["PolicyRow", "RowTable", "SeedStats", "TableSettings", "TrainingTotals"]
