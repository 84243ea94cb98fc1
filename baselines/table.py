"""The comparison's table: on the terminal (rich) and as markdown."""

from __future__ import annotations

from typing import Any

import numpy as np


def fmt_value(
    value: float | None, ci: float | None = None, pct: bool = False, digits: int = 2
) -> str:
    """``value`` (± the CI half-width); a rate's interval is shown clipped to [0, 100] %."""
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return "-"
    if pct:
        s = f"{100 * value:.0f}%"
        if ci is not None:
            lo, hi = max(0.0, value - ci), min(1.0, value + ci)
            s += f" [{100 * lo:.0f}-{100 * hi:.0f}]"
        return s
    s = f"{value:.{digits}f}"
    if ci is not None:
        s += f" ± {ci:.{digits}f}"
    return s


def table_rows(result: dict[str, Any], full_reason: bool = True) -> list[list[str]]:
    """The comparison table as strings (one list per policy), for the console and Markdown."""
    out = []
    for name, row in result["policies"].items():
        label = name + (" (privileged)" if row.get("privileged") else "")
        if row["kind"] == "certified":
            syn = row.get("synthesis", {})
            steps, wall = "0 (synthesis)", fmt_value(syn.get("wall_time_s"), digits=1) + " s"
        elif row["kind"] == "learned":
            tr = row["training"]
            steps = f"{tr['timesteps_per_seed']:,} x {len(tr['seeds'])}"
            wall = fmt_value(tr["wall_time_s"], digits=1) + " s"
        else:
            steps, wall = "0", "-"
        if not row["available"]:
            reason = row["reason"] if full_reason else "see below"
            out.append([label, f"not available: {reason}", "", "", "", "", steps, wall])
            continue
        m, c = row["metrics"], row["ci95"]
        out.append([
            label,
            fmt_value(m["satisfaction_rate"], c.get("satisfaction_rate"), pct=True),
            fmt_value(m["violation_rate"], c.get("violation_rate"), pct=True),
            fmt_value(m["violation_step_rate"], None, digits=4),
            str(row["violations"]),
            fmt_value(m["mean_cycles"], c.get("mean_cycles")),
            steps,
            wall,
        ])  # fmt: skip
    return out


TABLE_HEADER = ["policy", "satisfied", "violating ep.", "viol./step", "violations",
                "cycles/ep", "training steps", "train/synth time"]  # fmt: skip
"""Columns: satisfaction rate, share of episodes with a violation, violating steps per step,
violating steps over all evaluation episodes, mean accepting visits per episode, training
timesteps (per seed x seeds), wall time of training (all seeds) or of synthesis."""


def render_table(result: dict[str, Any]) -> Any:
    """A rich table of the comparison."""
    from rich.table import Table

    s = result["settings"]
    t = Table(
        title=f"{result['env_id']}: {s['episodes']} evaluation episodes (seed {s['eval_seed']}), "
        f"satisfied = no violation and >= {s['k_cycles']} cycles; ± = 95% CI over "
        f"{len(s['seeds'])} training seeds"
    )
    for h in TABLE_HEADER:
        t.add_column(h, justify="left" if h == "policy" else "right", no_wrap=h == "policy")
    for r in table_rows(result, full_reason=False):
        t.add_row(*r)
    return t


def unavailable_notes(result: dict[str, Any]) -> list[str]:
    """One line per policy that is not available, with the reason."""
    return [f"{name}: not available: {row['reason']}"
            for name, row in result["policies"].items() if not row["available"]]  # fmt: skip


def markdown_table(result: dict[str, Any]) -> str:
    """The comparison table in Markdown (for the README)."""
    lines = ["| " + " | ".join(TABLE_HEADER) + " |", "|" + "---|" * len(TABLE_HEADER)]
    for r in table_rows(result):
        lines.append("| " + " | ".join(c.replace("|", "/") for c in r) + " |")
    return "\n".join(lines)
