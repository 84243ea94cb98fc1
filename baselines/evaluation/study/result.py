"""The study's result, rebuilt from whatever records exist: one row per planned row, with how
many of its planned seeds are done, and the throughput the records measured.

Only records whose digest matches the current code and settings count; the others are listed
as ``stale`` (or ``refused``, when they cannot be read)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.evaluation.budgets import Budget
from baselines.evaluation.rows import PolicyRow, SeedStats, TableSettings, TrainingTotals
from baselines.evaluation.study.digest import run_digest
from baselines.evaluation.study.plan import Run, StudySettings, plan_runs
from baselines.evaluation.study.records import load_records

ROW_OBSERVATION = {
    "certified": "colour (the controller's memory)",
    "ppo-fullstate": "true state + automaton state (PRIVILEGED, sanity row)",
    "ppo-privileged": "colour + automaton state (PRIVILEGED)",
    "ppo-belief": "knowledge set of (cell, task state) pairs tracked from the colours",
    "random": "none",
    "shielded-random": "none: uniform over the inputs the certified shield allows",
}
"""What a row observes (every other row: the colour)."""
PRIVILEGED_ROWS = ("ppo-fullstate", "ppo-privileged")


@dataclass
class StudyResult:
    """The study of one environment from its current records (the comparison's shape:
    :class:`baselines.evaluation.rows.RowTable`). ``records`` are the current records' JSON
    documents; ``runs_planned`` / ``runs_done`` count every run of the plan."""

    env_id: str
    budget: str
    settings: TableSettings
    policies: dict[str, PolicyRow]
    runs_planned: int
    runs_done: int
    stale: list[str]
    refused: list[str]
    records: list[dict[str, Any]]


def study_result(
    env_id: str,
    budget: Budget,
    root: Path,
    *,
    eval_seed: int = 10_000,
    k_cycles: int = 2,
    env_kwargs: dict[str, Any] | None = None,
) -> StudyResult:
    """The result of the study of ``env_id`` from its records under ``root``."""
    s = StudySettings.of(budget, eval_seed, k_cycles, env_kwargs)
    records, refused = load_records(Path(root), env_id)
    plan = plan_runs(env_id, budget)
    by_row: dict[str, list[tuple[Run, dict[str, Any] | None]]] = {}
    stale: list[str] = []
    for run in plan:
        rec = records.get(run.name)
        if rec is not None and rec["digest"] != run_digest(run, s):
            stale.append(run.name)
            rec = None
        by_row.setdefault(run.row, []).append((run, rec))
    order = sorted(by_row, key=lambda n: (n == "random", n != "certified"))  # stable otherwise
    rows = {name: _row(name, by_row[name], budget) for name in order}
    return StudyResult(
        env_id=env_id,
        budget=budget.name,
        settings=TableSettings(
            budget.timesteps, tuple(budget.seeds), budget.episodes, eval_seed, k_cycles
        ),
        policies=rows,
        runs_planned=len(plan),
        runs_done=sum(r.seeds_done or 0 for r in rows.values()),
        stale=stale,
        refused=refused,
        records=[rec for name, rec in records.items() if name not in stale],
    )


def _row(name: str, entries: list[tuple[Run, dict[str, Any] | None]], budget: Budget) -> PolicyRow:
    """One row from its planned runs and their current records (``None``: not done)."""
    kind = entries[0][0].kind
    done = [rec for _, rec in entries if rec is not None]
    privileged = any(rec.get("privileged") for rec in done) or name in PRIVILEGED_ROWS
    row = PolicyRow(
        kind,
        privileged,
        ROW_OBSERVATION.get(name, "colour"),
        seeds_planned=len(entries),
        seeds_done=len(done),
        seeds=[rec["seed"] for rec in done],
    )
    unavailable = [rec for rec in done if not rec.get("available", True)]
    if not done:
        row.reason = f"not run yet (0 of {len(entries)} runs)"
    elif unavailable:
        row.reason = unavailable[0].get("reason") or "not available"
    else:
        row.evaluation = SeedStats.of([rec["eval"]["deterministic"] for rec in done])
        if all("stochastic" in rec["eval"] for rec in done) and kind == "learned":
            row.stochastic = SeedStats.of([rec["eval"]["stochastic"] for rec in done])
    if kind == "learned":
        trs = [rec["training"] for rec in done if "training" in rec]
        row.training = TrainingTotals(
            timesteps_per_seed=budget.timesteps,
            seeds=row.seeds or [],
            wall_time_s=float(sum(t["wall_time_s"] for t in trs)) if trs else None,
            violating_episodes=int(sum(t["violating_episodes"] for t in trs)),
            episodes=int(sum(t["episodes"] for t in trs)),
        )
        row.curves = [rec["curve"] for rec in done if (rec.get("curve") or {}).get("timesteps")]
    elif kind == "certified" and done:
        row.synthesis = done[0].get("synthesis", {})
    return row


@dataclass(frozen=True)
class RowThroughput:
    """A row's finished runs: their count, mean training steps/s, mean wall time of a whole run
    (training and both evaluations) and the range of the 1-minute load averages seen."""

    runs: int
    steps_per_s: float | None
    run_wall_s: float | None
    load: tuple[float, float] | None


@dataclass(frozen=True)
class Throughput:
    """Every row's throughput, the planned study's total wall time on ``workers`` processes at
    those speeds (``None`` while a row has no finished run) and the run time recorded so far."""

    rows: dict[str, RowThroughput]
    planned_total_s: float | None
    recorded_run_s: float
    workers: int


def _loads(recs: list[dict[str, Any]]) -> list[float]:
    return [x for r in recs for x in (r["load_avg"]["start"][0], r["load_avg"]["end"][0])]


def throughput(result: StudyResult, workers: int = 2) -> Throughput:
    """The measured speed of this machine under its recorded load, per row."""
    per: dict[str, RowThroughput] = {}
    total = 0.0
    known = True
    for name, row in result.policies.items():
        recs = [r for r in result.records if r["row"] == name]
        walls = [r["wall_time_s"] for r in recs]
        loads = _loads(recs)
        rates = [
            r["training"]["steps_per_s"]
            for r in recs
            if (r.get("training") or {}).get("steps_per_s")
        ]
        per[name] = RowThroughput(
            runs=len(recs),
            steps_per_s=float(np.mean(rates)) if rates else None,
            run_wall_s=float(np.mean(walls)) if walls else None,
            load=(float(min(loads)), float(max(loads))) if loads else None,
        )
        if walls:
            total += float(np.mean(walls)) * (row.seeds_planned or 0)
        else:
            known = False
    return Throughput(
        rows=per,
        planned_total_s=total / workers if known else None,
        recorded_run_s=float(sum(r["wall_time_s"] for r in result.records)),
        workers=workers,
    )


__all__ = ["RowThroughput", "StudyResult", "Throughput", "study_result", "throughput"]
