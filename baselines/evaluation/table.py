"""The comparison's table: on the terminal (rich) and as markdown."""

from __future__ import annotations

from typing import Any

from baselines.evaluation.formatting import fmt_pct, fmt_value
from baselines.evaluation.rows import PolicyRow, RowTable, SeedStats


def _rate(stats: SeedStats) -> str:
    """The satisfaction rate with its Wilson interval pooled over all evaluation episodes."""
    s = fmt_value(stats.metrics["satisfaction_rate"], None, pct=True)
    pooled = stats.pooled_ci95.get("satisfaction_rate")
    if pooled is not None:
        s += f" [{fmt_pct(pooled[0])}-{fmt_pct(pooled[1])}]"
    return s


def _spread(stats: SeedStats) -> str:
    sp = stats.spread.get("satisfaction_rate")
    if sp is None or len(stats.per_seed) < 2:
        return "-"
    return f"{fmt_pct(sp[0])}-{fmt_pct(sp[1])}%"


def _training_cells(row: PolicyRow) -> tuple[str, str, str]:
    """Training steps, training (or synthesis) time and violating training episodes."""
    if row.kind == "certified":
        syn = row.synthesis or {}
        return "0 (synthesis)", fmt_value(syn.get("wall_time_s"), digits=1) + " s", "0"
    if row.kind == "learned" and row.training is not None:
        tr = row.training
        steps = f"{tr.timesteps_per_seed:,} x {len(tr.seeds)}"
        return steps, fmt_value(tr.wall_time_s, digits=1) + " s", f"{tr.violating_episodes:,}"
    return "0", "-", "-"


def table_rows(result: RowTable, full_reason: bool = True) -> list[list[str]]:
    """The comparison table as strings (one list per policy), for the console and Markdown."""
    out = []
    for name, row in result.policies.items():
        label = name + (" (privileged)" if row.privileged else "")
        steps, wall, train_viol = _training_cells(row)
        ev = row.evaluation
        if ev is None:
            reason = row.reason if full_reason else "see below"
            out.append([label, f"not available: {reason}"] + [""] * 7 + [steps, wall])
            continue
        m = ev.metrics
        out.append(
            [
                label,
                _rate(ev),
                _spread(ev),
                _rate(row.stochastic) if row.stochastic else "-",
                fmt_value(m["violation_rate"], None, pct=True),
                fmt_value(row.stochastic.metrics["violation_rate"], None, pct=True)
                if row.stochastic
                else "-",
                str(ev.violations),
                fmt_value(m["mean_cycles"], ev.ci95.get("mean_cycles")),
                train_viol,
                steps,
                wall,
            ]
        )
    return out


TABLE_HEADER = [
    "policy",
    "satisfied (det.)",
    "seeds",
    "satisfied (stoch.)",
    "viol. ep. (det.)",
    "viol. ep. (stoch.)",
    "violations (det.)",
    "cycles/ep",
    "train. viol. ep.",
    "training steps",
    "train/synth time",
]
"""Columns: satisfaction rate of deterministic actions with the 95 % Wilson interval pooled over
all evaluation episodes of all training seeds, its range over the training seeds, the same with
sampled actions, share of evaluation episodes with a violation (deterministic, then sampled
actions), violating steps over all evaluation episodes (deterministic), mean accepting visits
per episode (± 95 % t-interval over seeds), training episodes with a violation (all seeds),
training timesteps (per seed x seeds), wall time of training (all seeds) or of synthesis."""


def render_table(result: RowTable) -> Any:
    """A rich table of the comparison."""
    from rich.table import Table

    s = result.settings
    t = Table(
        title=f"{result.env_id}: {s.episodes} evaluation episodes (seed {s.eval_seed}), "
        f"satisfied = no violation and >= {s.k_cycles} cycles; [..] = 95% Wilson interval "
        f"pooled over episodes, {len(s.seeds)} training seed(s)"
    )
    for h in TABLE_HEADER:
        t.add_column(h, justify="left" if h == "policy" else "right", no_wrap=h == "policy")
    for r in table_rows(result, full_reason=False):
        t.add_row(*r)
    return t


def unavailable_notes(result: RowTable) -> list[str]:
    """One line per policy that is not available, with the reason."""
    return [
        f"{name}: not available: {row.reason}"
        for name, row in result.policies.items()
        if not row.available
    ]


def markdown_table(result: RowTable) -> str:
    """The comparison table in Markdown (for the README)."""
    lines = ["| " + " | ".join(TABLE_HEADER) + " |", "|" + "---|" * len(TABLE_HEADER)]
    for r in table_rows(result):
        lines.append("| " + " | ".join(c.replace("|", "/") for c in r) + " |")
    return "\n".join(lines)


__all__ = [
    "TABLE_HEADER",
    "fmt_pct",
    "fmt_value",
    "markdown_table",
    "render_table",
    "table_rows",
    "unavailable_notes",
]
