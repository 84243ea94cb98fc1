"""What an evaluation measures: one record per episode, and the metrics of a policy over them."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from baselines.evaluation.intervals import wilson_interval

Trajectory = list[list[float]]
"""The true ``[x, y]`` positions along one episode."""

SAMPLING_DETERMINISTIC = "deterministic"
"""How an evaluation chose its actions: the policy's deterministic action."""
SAMPLING_SEEDED = "seeded per episode"
"""Sampled actions, the policy's generator seeded from each episode's seed (repeatable)."""
SAMPLING_UNSEEDED = "unseeded"
"""Sampled actions from a generator the harness did not seed (not repeatable)."""
PER_EPISODE_FIELDS = (
    "seed",
    "steps",
    "cycles",
    "violation_steps",
    "first_violation_step",
    "satisfied",
    "aborted",
)
"""The per-episode arrays :meth:`EvalMetrics.per_episode` keeps (``aborted``: a bool)."""
_HISTORICAL_RECORD = (
    "seed",
    "steps",
    "ret",
    "cost",
    "violation_steps",
    "cycles",
    "satisfied",
    "terminated",
    "aborted",
    "positions",
)
"""The fields of an episode record in :meth:`EvalMetrics.to_dict` (what the behaviour probes of
:mod:`baselines.evaluation.behaviour_ids` digest, so it keeps the form it had)."""


@dataclass
class EpisodeRecord:
    """What one episode produced. ``first_violation_step``: the step (1 = the first) at which
    the first violation happened, ``None`` when none did."""

    seed: int
    steps: int
    ret: float
    cost: float
    violation_steps: int
    cycles: int
    satisfied: bool
    terminated: bool
    aborted: str | None = None
    positions: Trajectory | None = None
    first_violation_step: int | None = None

    def to_dict(self) -> dict[str, Any]:
        """The record as :meth:`EvalMetrics.to_dict` writes it (the fields it has always had;
        the first violation step is in :meth:`EvalMetrics.per_episode`)."""
        return {k: getattr(self, k) for k in _HISTORICAL_RECORD}


@dataclass
class EvalMetrics:
    """Metrics of one policy over ``episodes`` seeded episodes.

    ``satisfaction_rate``: share of episodes with no violation and at least ``k_cycles``
    accepting visits within the horizon. ``violation_rate``: share of episodes with a violation;
    ``violation_step_rate``: violating steps over all steps; ``violations``: the total number of
    violating steps. ``steps_per_cycle``: all steps over all completed cycles (``None`` when no
    cycle was completed). ``satisfaction_ci95``: Wilson interval over the episodes.
    ``aborted_episodes``: episodes cut short because the controller raised
    :class:`synthesis.controller.refinement.ControllerError` (never expected of a sound
    abstraction). ``sampling``: how the actions were chosen (:data:`SAMPLING_DETERMINISTIC`,
    :data:`SAMPLING_SEEDED`, :data:`SAMPLING_UNSEEDED`); like the records, it is not in
    :meth:`summary` (whose form the behaviour probes digest) but in :meth:`record_summary`.
    """

    episodes: int
    seed: int
    k_cycles: int
    satisfaction_rate: float
    violation_rate: float
    violation_step_rate: float
    violations: int
    mean_cycles: float
    mean_return: float
    mean_cost: float
    mean_length: float
    steps_per_cycle: float | None
    satisfaction_ci95: tuple[float, float]
    wall_time_s: float
    aborted_episodes: int = 0
    records: list[EpisodeRecord] = field(default_factory=list, repr=False)
    sampling: str = SAMPLING_DETERMINISTIC

    def summary(self) -> dict[str, Any]:
        """The JSON-ready metrics without the per-episode records (and without ``sampling``:
        this form is what the behaviour probes digest)."""
        d = {k: v for k, v in asdict(self).items() if k not in ("records", "sampling")}
        d["satisfaction_ci95"] = list(self.satisfaction_ci95)
        return d

    def to_dict(self, with_records: bool = False) -> dict[str, Any]:
        d = self.summary()
        if with_records:
            d["records"] = [r.to_dict() for r in self.records]
        return d

    def per_episode(self) -> dict[str, list[Any]]:
        """The episodes one by one: a list per name of :data:`PER_EPISODE_FIELDS`, in episode
        order (``aborted``: whether the episode was cut short)."""
        out: dict[str, list[Any]] = {k: [] for k in PER_EPISODE_FIELDS}
        for r in self.records:
            for k in PER_EPISODE_FIELDS:
                v = getattr(r, k)
                out[k].append(v is not None if k == "aborted" else v)
        return out

    def record_summary(self) -> dict[str, Any]:
        """:meth:`summary` with ``sampling`` and the :meth:`per_episode` arrays: what a study
        record keeps of an evaluation."""
        return {**self.summary(), "sampling": self.sampling, "per_episode": self.per_episode()}

    @classmethod
    def from_summary(cls, summary: dict[str, Any]) -> EvalMetrics:
        """The metrics of a :meth:`summary` or :meth:`record_summary` (read back from JSON),
        without episode records."""
        names = [k for k in cls.__dataclass_fields__ if k != "records" and k in summary]
        fields = {k: summary[k] for k in names}
        fields["satisfaction_ci95"] = tuple(fields["satisfaction_ci95"])
        return cls(**fields, records=[])


METRIC_NAMES = (
    "satisfaction_rate",
    "violation_rate",
    "violation_step_rate",
    "mean_cycles",
    "mean_return",
    "mean_length",
    "steps_per_cycle",
)
"""The per-policy metrics that :func:`baselines.evaluation.aggregate.aggregate` combines over
training seeds."""


def metrics_from_records(
    records: Sequence[EpisodeRecord],
    *,
    seed: int,
    k_cycles: int,
    wall_time_s: float = 0.0,
    sampling: str = SAMPLING_DETERMINISTIC,
) -> EvalMetrics:
    """Summarise episode records into :class:`EvalMetrics`."""
    n = len(records)
    if n == 0:
        raise ValueError("no episode records to summarise")
    total_steps = sum(r.steps for r in records)
    total_cycles = sum(r.cycles for r in records)
    sat = sum(r.satisfied for r in records)
    return EvalMetrics(
        episodes=n,
        seed=seed,
        k_cycles=k_cycles,
        satisfaction_rate=sat / n,
        violation_rate=sum(r.violation_steps > 0 for r in records) / n,
        violation_step_rate=sum(r.violation_steps for r in records) / max(total_steps, 1),
        violations=int(sum(r.violation_steps for r in records)),
        mean_cycles=total_cycles / n,
        mean_return=float(np.mean([r.ret for r in records])),
        mean_cost=float(np.mean([r.cost for r in records])),
        mean_length=total_steps / n,
        steps_per_cycle=(total_steps / total_cycles) if total_cycles else None,
        satisfaction_ci95=wilson_interval(sat, n),
        wall_time_s=wall_time_s,
        aborted_episodes=sum(r.aborted is not None for r in records),
        records=list(records),
        sampling=sampling,
    )


__all__ = [
    "METRIC_NAMES",
    "PER_EPISODE_FIELDS",
    "SAMPLING_DETERMINISTIC",
    "SAMPLING_SEEDED",
    "SAMPLING_UNSEEDED",
    "EpisodeRecord",
    "EvalMetrics",
    "Trajectory",
    "metrics_from_records",
]
