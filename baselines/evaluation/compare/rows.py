"""The comparison's rows: the certified controller, every learned variant, the random policy."""

from __future__ import annotations

from pathlib import Path

from baselines.agents.certified import Certified
from baselines.agents.ppo import PRIVILEGED, split_variant, training_env_kwargs
from baselines.evaluation.compare.config import CompareConfig
from baselines.evaluation.compare.jobs import Evaluated, Trained
from baselines.evaluation.rows import PolicyRow, SeedStats, TrainingTotals

OBSERVATION = {
    "certified": "colour (the controller's memory)",
    "mlp": "colour",
    "framestack": "last colours (frame stack)",
    "lstm": "colour (LSTM memory)",
    "privileged": "colour + automaton state (PRIVILEGED)",
    "fullstate": "true state + automaton state (PRIVILEGED, sanity row)",
    "shielded": "last colours (frame stack), inside the certified safety shield",
    "shielded-mlp": "colour and last input, inside the certified safety shield (no history)",
    "belief": "knowledge set of (cell, task state) pairs tracked from the colours",
    "lagrangian": "last colours (frame stack), PPO-Lagrangian on the cost",
    "random": "none",
    "shielded-random": "none: uniform over the inputs the certified shield allows",
}
"""What each policy observes, by variant (the certified and random rows by name)."""


def train_key(variant: str, seed: int) -> str:
    """The name of the training run of ``variant`` on ``seed`` (and of its evaluation)."""
    return f"ppo-{variant}-seed{seed}"


def certified_row(cert: Certified, evals: dict[str, Evaluated]) -> PolicyRow:
    """The certified controller's row: its evaluation, or why there is none."""
    row = PolicyRow(
        "certified",
        False,
        OBSERVATION["certified"],
        synthesis={
            "wall_time_s": cert.wall_time_s,
            "cached": cert.cached,
            "report": cert.report,
            "controller_file": str(cert.path) if cert.path else None,
        },
    )
    if cert.policy is None:
        row.reason = cert.reason
    else:
        row.evaluation = SeedStats.of([evals["certified"].evaluation.summary])
    return row


def learned_row(
    variant: str, config: CompareConfig, trained: dict[str, Trained], evals: dict[str, Evaluated]
) -> PolicyRow:
    """The row of one PPO variant over every training seed of the budget."""
    budget = config.budget
    base, shaped = split_variant(variant)
    obs = OBSERVATION[base] + (", trained with distance shaping" if shaped else "")
    row = PolicyRow("learned", base in PRIVILEGED, obs)
    keys = [train_key(variant, seed) for seed in budget.seeds]
    runs = [trained[k] for k in keys]
    errors = [r.error for r in runs if r.error is not None]
    if errors:
        row.reason = errors[0]
        row.training = TrainingTotals(budget.timesteps, [], None, 0)
        return row
    row.evaluation = SeedStats.of([evals[k].evaluation.summary for k in keys])
    row.stochastic = SeedStats.of([evals[k + "-stochastic"].evaluation.summary for k in keys])
    row.shaped = shaped
    row.hyper = (runs[0].config or {})["hyper"]
    row.training_env_kwargs = training_env_kwargs(variant, config.env_kwargs, row.hyper["gamma"])
    summaries = [r.summary for r in runs if r.summary is not None]
    row.training = TrainingTotals(
        timesteps_per_seed=budget.timesteps,
        seeds=list(budget.seeds),
        wall_time_s=float(sum(t.wall_time_s for t in summaries)),
        violating_episodes=int(sum(t.violating_episodes for t in summaries)),
        episodes=int(sum(t.episodes for t in summaries)),
        timesteps=int(sum(t.timesteps for t in summaries)),
        violation_steps=int(sum(t.violation_steps for t in summaries)),
        per_seed=[t.to_dict() for t in summaries],
        logs=[str(Path(r.out_dir or "") / "training_log.csv") for r in runs],
    )
    return row


def shielded_random_row(evals: dict[str, Evaluated], reason: str | None) -> PolicyRow:
    """Uniformly random inputs inside the certified shield: the shield's share, no learning
    (``reason``: why there is no shield)."""
    row = PolicyRow("shielded-random", False, OBSERVATION["shielded-random"])
    if "shielded-random" in evals:
        row.evaluation = SeedStats.of([evals["shielded-random"].evaluation.summary])
    else:
        row.reason = reason or "no certified shield"
    return row


def random_row(evals: dict[str, Evaluated]) -> PolicyRow:
    """The random policy's row."""
    return PolicyRow(
        "random",
        False,
        OBSERVATION["random"],
        evaluation=SeedStats.of([evals["random"].evaluation.summary]),
    )


__all__ = [
    "OBSERVATION",
    "certified_row",
    "learned_row",
    "random_row",
    "shielded_random_row",
    "train_key",
]
