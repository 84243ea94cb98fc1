"""The study's section of ``docs/comparison.md``, and the files beside the records.

:func:`study_markdown` renders :func:`baselines.evaluation.study.result.study_result` with a
"seeds done" column, states how many of the planned runs are complete, labels every row with
fewer seeds than planned *incomplete*, adds the statistics over training seeds (IQM and mean
with bootstrap intervals, :mod:`baselines.evaluation.study.seed_statistics`), the seed-level
tests with their Holm-adjusted p-values and the throughput per variant;
:func:`write_study_outputs` writes it (``table.md``) and the plots next to the records.

Every rate is labelled with how it was measured: "(det.)" for the deterministic actions,
"(sampled)" for actions drawn from the policy's distribution, "pooled episodes" for a Wilson
interval over all evaluation episodes of a row's seeds (one Bernoulli trial per episode: too
narrow for a learned row, whose replications are its seeds). Sampled evaluations recorded
before the harness seeded the sampling per episode are marked unseeded.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from baselines.evaluation.budgets import Budget
from baselines.evaluation.formatting import fmt_duration, fmt_pct
from baselines.evaluation.rows import PolicyRow, SeedStats
from baselines.evaluation.study.plots import cost_plot, curve_plot, profile_plot, seed_plot
from baselines.evaluation.study.records import SAMPLING_SEEDED, sampling_of
from baselines.evaluation.study.result import StudyResult, Throughput, study_result, throughput
from baselines.evaluation.study.seed_statistics import Estimate, seed_estimates, settings_line
from baselines.evaluation.study.stats import compare_rows, comparisons_markdown, seed_rates
from baselines.evaluation.table import table_rows

HEADER = [
    "policy",
    "seeds done",
    "satisfied (det.), pooled episodes",
    "per-seed range (det.)",
    "satisfied (sampled), pooled episodes",
    "viol. ep. (det.)",
    "viol. ep. (sampled)",
    "violations (det.)",
    "cycles/ep (det.)",
    "train. viol. ep.",
    "training steps",
    "train/synth time",
]
"""The study table's columns (the comparison's, with every rate labelled)."""
UNSEEDED_MARK = "†"
"""Marks a sampled-action figure whose records did not seed the sampling per episode."""


def _unseeded(row: PolicyRow) -> bool:
    """Whether any seed's sampled evaluation was made without per-episode seeding."""
    st = row.stochastic
    return st is not None and any(sampling_of(s) != SAMPLING_SEEDED for s in st.per_seed)


def _label_rows(result: StudyResult) -> list[list[str]]:
    out = []
    for row, cells in zip(result.policies.values(), table_rows(result), strict=True):
        done, planned = row.seeds_done or 0, row.seeds_planned or 0
        if _unseeded(row):
            cells[3] += f" {UNSEEDED_MARK}"
            cells[5] += f" {UNSEEDED_MARK}"
        if row.evaluation is not None and row.kind != "learned":
            cells[1] += " (one policy)"
        if done == 0:
            cells[1] = "not run yet"
            cells[-1] = "-"
        if done < planned and done > 0:
            cells[0] += f" **(incomplete: {done} of {planned})**"
        cells.insert(1, f"{done} of {planned}")
        out.append(cells)
    return out


def _legend(res: StudyResult) -> list[str]:
    lines = [
        "",
        "[..] = 95 % Wilson interval over the pooled evaluation episodes of all the row's "
        "seeds: it counts every episode as an independent trial, which the episodes of one "
        "trained policy are not, so for a learned row it is far too narrow; the intervals over "
        "training seeds are below. For a row with one policy and no training seeds (marked "
        "*one policy*: certified, random) it is the interval over that policy's episodes. "
        "(det.): deterministic actions; (sampled): actions drawn from the policy's "
        "distribution. viol. ep.: share of evaluation episodes with a violation (mean over "
        "seeds).",
    ]
    if any(_unseeded(r) for r in res.policies.values()):
        lines += [
            "",
            f"{UNSEEDED_MARK} sampled actions not seeded per episode: these records were made "
            "before the harness seeded the sampling from the episode seed, so a rerun draws "
            "other actions and gives other sampled figures.",
        ]
    return lines


def _est(e: Estimate) -> str:
    return f"{fmt_pct(e.point)}% [{fmt_pct(e.low)}-{fmt_pct(e.high)}]"


def _seed_cells(stats: SeedStats | None) -> list[str]:
    """IQM and mean with their bootstrap intervals, or why there are none."""
    if stats is None:
        return ["-", "-"]
    rates = stats.rates
    if len(rates) < 2:
        return ["1 seed: no interval", "1 seed: no interval"]
    est = seed_estimates(rates)
    return [_est(est.iqm), _est(est.mean)]


def _seed_lines(res: StudyResult) -> list[str]:
    """The rows' satisfaction over training seeds: rliable's IQM and mean with intervals."""
    lines = [
        "",
        "Over training seeds: each training seed counts once; IQM = interquartile mean of the "
        f"per-seed satisfaction rates (with 5 seeds: the mean of the middle 3); "
        f"{settings_line()}. A bootstrap over 5 seeds cannot reach outside their range: "
        "[0-0] says that every seed was at 0 %, not that the rate is known to be 0.",
        "",
        "| row | seeds | IQM satisfied (det.) | mean satisfied (det.) | IQM satisfied (sampled) "
        "| mean satisfied (sampled) |",
        "|---|---|---|---|---|---|",
    ]
    for name, row in res.policies.items():
        ev = row.evaluation
        if ev is None:
            continue
        if row.kind != "learned":
            one = ev.per_seed[0]
            lo, hi = one["satisfaction_ci95"]
            cell = (
                f"one policy: {fmt_pct(one['satisfaction_rate'])}% [{fmt_pct(lo)}-"
                f"{fmt_pct(hi)}] over its {one['episodes']} episodes (Wilson)"
            )
            lines.append(f"| {name} | {len(ev.per_seed)} | {cell} | - | - | - |")
            continue
        mark = f" {UNSEEDED_MARK}" if _unseeded(row) else ""
        det = _seed_cells(ev)
        sto = [c + mark if c != "-" else c for c in _seed_cells(row.stochastic)]
        lines.append(f"| {name} | {len(seed_rates(row))} | " + " | ".join(det + sto) + " |")
    return lines


def _machine_lines(res: StudyResult, tp: Throughput, workers: int) -> list[str]:
    """Where and under what load the records were made, and how long the plan takes."""
    recs = res.records
    if not recs:
        return []
    m = recs[0]["machine"]
    nices = sorted({r["machine"].get("nice") for r in recs}, key=str)
    nice = "/".join(str(v) for v in nices)
    loads = [x for r in recs for x in (r["load_avg"]["start"][0], r["load_avg"]["end"][0])]
    first = min(r.get("started_utc", r["finished_utc"]) for r in recs)
    last = max(r["finished_utc"] for r in recs)
    lines = [
        "",
        f"Machine: `{m['host']}`, {m['cpus']} CPU cores shared with other jobs, "
        f"runs at nice {nice}; 1-minute load average {min(loads):.1f}-"
        f"{max(loads):.1f} at the runs' starts and ends. Records from {first} to "
        f"{last}; the finished runs took {fmt_duration(tp.recorded_run_s)} of run "
        "wall time in all.",
    ]
    if tp.planned_total_s is not None:
        lines.append(
            f"At these speeds the whole plan takes about "
            f"{fmt_duration(tp.planned_total_s)} on {workers} worker processes."
        )
    return lines


def _throughput_lines(tp: Throughput) -> list[str]:
    lines = [
        "",
        "Throughput (from the study's own runs): ",
        "",
        "| row | runs | training steps/s | wall time per run | load avg. |",
        "|---|---|---|---|---|",
    ]
    for name, t in tp.rows.items():
        if not t.runs or t.run_wall_s is None or t.load is None:
            lines.append(f"| {name} | 0 | - | - | - |")
            continue
        sps = f"{t.steps_per_s:,.0f}" if t.steps_per_s else "-"
        lines.append(
            f"| {name} | {t.runs} | {sps} | {t.run_wall_s:.0f} s | "
            f"{t.load[0]:.1f}-{t.load[1]:.1f} |"
        )
    return lines


def study_markdown(
    env_id: str, budget: Budget, root: Path, workers: int = 2, res: StudyResult | None = None
) -> str:
    """The study's section for ``docs/comparison.md``: completeness, machine, load, wall
    times, the table and the throughput per variant (from ``res`` when the caller has already
    built :func:`study_result`)."""
    res = study_result(env_id, budget, root) if res is None else res
    tp = throughput(res, workers)
    lines = [f"#### {env_id}", ""]
    complete = sum(r.seeds_done == r.seeds_planned for r in res.policies.values())
    eval_seed, k_cycles = res.settings.eval_seed, res.settings.k_cycles
    lines.append(
        f"**{res.runs_done} of {res.runs_planned} planned runs complete** "
        f"({complete} of {len(res.policies)} rows have all their seeds). Budget "
        f"`{budget.name}`: {budget.timesteps:,} PPO steps per run, seeds "
        f"{','.join(map(str, budget.seeds))}, {budget.episodes} evaluation episodes per policy "
        f"(reset seeds {eval_seed}..{eval_seed + budget.episodes - 1}); satisfied = no "
        f"violation and >= {k_cycles} cycles. A row's rates pool the episodes of its "
        "finished seeds only; a row marked *incomplete* is not the planned measurement."
    )
    lines += _machine_lines(res, tp, workers)
    if res.stale:
        lines += [
            "",
            f"Not counted (recorded with other code or settings): {', '.join(res.stale)}.",
        ]
    for msg in res.refused:
        lines += ["", f"Refused: {msg}"]
    lines += ["", "| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    for cells in _label_rows(res):
        lines.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
    lines += _legend(res)
    if any(r.kind == "learned" and r.evaluation is not None for r in res.policies.values()):
        lines += _seed_lines(res)
    comps = compare_rows(res)
    if comps:
        lines += ["", comparisons_markdown(comps).rstrip("\n")]
    lines += _throughput_lines(tp)
    return "\n".join(lines) + "\n"


def write_study_outputs(
    env_id: str, budget: Budget, root: Path, out: Path | None = None, **study: Any
) -> str:
    """``table.md``, ``training_cost.png``, ``learning_curves.png``, ``per_seed.png`` and
    ``performance_profile.png`` next to the records of ``env_id`` (when it has a folder of
    records), or in ``out/<env id>`` when given; returns the table's markdown. The records are
    read once; ``study`` goes to :func:`study_result` (``eval_seed``, ``k_cycles``,
    ``env_kwargs``)."""
    res = study_result(env_id, budget, root, **study)
    md = study_markdown(env_id, budget, root, res=res)
    folder = Path(root if out is None else out) / env_id
    if (Path(root) / env_id).exists():
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "table.md").write_text(md)
        cost_plot(res, folder / "training_cost.png")
        curve_plot(res, folder / "learning_curves.png")
        seed_plot(res, folder / "per_seed.png")
        profile_plot(res, folder / "performance_profile.png")
    return md


__all__ = ["HEADER", "UNSEEDED_MARK", "study_markdown", "write_study_outputs"]
