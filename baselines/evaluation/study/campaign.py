"""The full study over several environments: run what has no record, rebuild every table.

:func:`run_campaign` runs :func:`baselines.evaluation.study.run.run_study` for each environment
(unless ``table_only``), then writes every environment's table and plots next to its records
(:func:`baselines.evaluation.study.table.write_study_outputs`) and returns the tables' markdown,
the block :func:`baselines.evaluation.study.docs.update_doc` puts into ``docs/comparison.md``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from baselines.evaluation.budgets import Budget, floor_budget
from baselines.evaluation.study.plan import parse_shard
from baselines.evaluation.study.run import SCRATCH, run_study
from baselines.evaluation.study.table import write_study_outputs

STUDY_ENVS = ("ABoCD-Tiles-v0", "ABoCD-NoisyPosition-v0", "ABoCD-PaperTiles-v0")
"""The environments of the recorded study: every registered floor of the robot (the point-mass
id ``ABoCD-PointTiles-v0`` is a test system, not a study floor)."""


@dataclass(frozen=True)
class Campaign:
    """The environments, the budget, the study directory of records (``root``) and the scratch
    directory; how to run (``workers`` processes, a ``shard_spec`` ``"i/n"``, a ``ray``
    address); ``table_only`` runs nothing."""

    envs: tuple[str, ...]
    budget: Budget
    root: Path
    scratch: Path = SCRATCH
    workers: int = 1
    shard_spec: str | None = None
    ray: str | None = None
    table_only: bool = False


@dataclass(frozen=True)
class CampaignOutcome:
    """Every environment's table (markdown, joined) and how many runs failed."""

    table: str
    failed: int
    counts: dict[str, dict[str, int]]


def run_campaign(c: Campaign, log: TextIO | None = None) -> CampaignOutcome:
    """Run (unless ``c.table_only``) and tabulate the study of every environment of ``c``;
    ``ValueError`` names a bad shard. Progress goes to ``log`` (default stderr)."""
    out = log or sys.stderr
    parse_shard(c.shard_spec)
    counts: dict[str, dict[str, int]] = {}
    budgets = {env_id: floor_budget(env_id, c.budget) for env_id in c.envs}
    if not c.table_only:
        for env_id in c.envs:
            counts[env_id] = run_study(
                env_id,
                budgets[env_id],
                c.root,
                scratch=c.scratch,
                workers=c.workers,
                shard_spec=c.shard_spec,
                ray=c.ray,
                log=out,
            )
            print(f"{env_id}: {counts[env_id]}", file=out)
    table = "\n".join(write_study_outputs(e, budgets[e], c.root) for e in c.envs)
    return CampaignOutcome(table, sum(n["failed"] for n in counts.values()), counts)


__all__ = ["STUDY_ENVS", "Campaign", "CampaignOutcome", "run_campaign"]
