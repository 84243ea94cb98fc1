"""The study's pictures: training cost against steps per row, the learning curve of every seed,
every seed of every row, and the performance profiles over training seeds."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from baselines.evaluation.plots import COLOURS, pyplot
from baselines.evaluation.study.result import StudyResult
from baselines.evaluation.study.seed_statistics import performance_profiles
from baselines.evaluation.study.stats import LEARNED_AT


def _save(fig: Any, title: str, path: Path) -> bool:
    """Title, lay out, write and close ``fig``; ``True`` (the plot was written)."""
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    pyplot().close(fig)
    return True


def cost_plot(res: StudyResult, path: Path) -> bool:
    """Cumulative training cost against environment steps, one line per learned row (mean over
    its finished seeds), and the satisfied share of the last 50 training episodes; ``False``
    when no learned run is recorded yet."""
    learned = [(n, r) for n, r in res.policies.items() if r.curves]
    if not learned:
        return False
    plt = pyplot()
    grid = np.linspace(0, res.settings.timesteps, 60)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.6))
    for name, row in learned:
        curves = row.curves or []
        cost = np.array(
            [np.interp(grid, c["timesteps"], c["cum_violation_steps"], left=0) for c in curves]
        )
        sat = np.array(
            [np.interp(grid, c["timesteps"], c["satisfied_last50"], left=0) for c in curves]
        )
        lab = f"{name} ({len(curves)} of {row.seeds_planned} seeds)"
        col = COLOURS.get(name)
        a1.plot(grid, cost.mean(0), label=lab, color=col)
        a2.plot(grid, sat.mean(0), label=lab, color=col)
    a1.plot(grid, 0 * grid, ":", color="black", label="certified: 0 by construction")
    a1.set_ylabel("cumulative training cost (violations)")
    a2.set_ylabel("satisfied share, last 50 training episodes")
    for a in (a1, a2):
        a.set_xlabel("environment steps during training (per seed)")
        a.grid(alpha=0.3)
    a1.legend(fontsize=7, loc="upper left")
    return _save(fig, f"{res.env_id}: training cost and progress, mean over finished seeds", path)


def seed_plot(res: StudyResult, path: Path) -> bool:
    """Every finished seed of every row as a dot: satisfaction (deterministic actions filled,
    sampled actions hollow) with the "learned" threshold, and cycles per episode; ``False`` when
    no run is recorded yet."""
    rows = [(n, r) for n, r in res.policies.items() if r.per_seed]
    if not rows:
        return False
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 0.42 * len(rows) + 1.6), sharey=True)
    for y, (name, row) in enumerate(rows):
        col = COLOURS.get(name, "tab:gray")
        det = row.per_seed
        sto = row.stochastic.per_seed if row.stochastic else []
        dy = np.linspace(-0.2, 0.2, len(det)) if len(det) > 1 else np.zeros(1)
        a1.scatter([100 * s["satisfaction_rate"] for s in det], y + dy, color=col, s=28, zorder=3)
        if sto:
            a1.scatter(
                [100 * s["satisfaction_rate"] for s in sto],
                y + dy[: len(sto)],
                facecolors="none",
                edgecolors=col,
                s=28,
                zorder=3,
            )
        a2.scatter([s["mean_cycles"] for s in det], y + dy, color=col, s=28, zorder=3)
    a1.axvline(100 * LEARNED_AT, color="black", ls=":", lw=1)
    a1.scatter([], [], color="gray", s=28, label="deterministic actions")
    a1.scatter([], [], facecolors="none", edgecolors="gray", s=28, label="sampled actions")
    a1.plot([], [], color="black", ls=":", lw=1, label=f"learned (>= {100 * LEARNED_AT:.0f} %)")
    a1.set_yticks(range(len(rows)), [f"{n} ({r.seeds_done} of {r.seeds_planned})" for n, r in rows])
    a1.invert_yaxis()
    a1.set_xlim(-4, 104)
    a1.set_xlabel("satisfied episodes per training seed (%)")
    a2.set_xlabel("completed cycles per episode, per training seed (deterministic)")
    for a in (a1, a2):
        a.grid(alpha=0.3, axis="x")
    a1.legend(fontsize=7, loc="lower right")
    title = (
        f"{res.env_id}: every training seed of every row, "
        f"{res.settings.episodes} evaluation episodes each"
    )
    return _save(fig, title, path)


def profile_plot(res: StudyResult, path: Path) -> bool:
    """rliable's performance profiles of the learned rows: the share of a row's training seeds
    whose satisfaction rate exceeds tau, against tau, with the 95 % bootstrap band over seeds;
    deterministic actions left, sampled right. ``False`` when no learned row has a seed."""
    rows = [(n, r) for n, r in res.policies.items() if r.kind == "learned" and r.per_seed]
    if not rows:
        return False
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.8), sharey=True)
    for ax, mode in zip(axes, ("deterministic", "sampled"), strict=True):
        rates = {}
        for name, row in rows:
            stats = row.evaluation if mode == "deterministic" else row.stochastic
            if stats is not None:
                rates[name] = stats.rates
        prof = performance_profiles(rates)
        x = 100 * prof.taus
        for name, y in prof.profiles.items():
            col = COLOURS.get(name)
            zero = ", all at 0 %" if max(rates[name]) == 0 else ""
            label = f"{name} ({len(rates[name])} seeds{zero})"
            ax.plot(x, y, color=col, lw=1.6, label=label, drawstyle="steps-post")
            ax.fill_between(
                x, prof.low[name], prof.high[name], color=col, alpha=0.12, lw=0, step="post"
            )
        ax.axvline(100 * LEARNED_AT, color="black", ls=":", lw=1)
        ax.set_xlabel(f"satisfaction rate tau (%), {mode} actions")
        ax.set_xlim(0, 100)
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("share of training seeds with satisfaction > tau")
    axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    title = (
        f"{res.env_id}: performance profiles over training seeds (rliable score distributions, "
        f"95 % stratified-bootstrap bands, {prof.reps:,} resamples)"
    )
    return _save(fig, title, path)


def curve_plot(res: StudyResult, path: Path) -> bool:
    """The learning curve of every training seed, one panel per learned row: the satisfied
    share of the last 50 training episodes against environment steps, with the "learned"
    threshold. The curves are sampled at most 40 times per seed (``execute.CURVE_POINTS``), so a
    lone satisfied episode may fall between samples. ``False`` when no learned run has a curve
    yet."""
    learned = [(n, r) for n, r in res.policies.items() if r.curves]
    if not learned:
        return False
    plt = pyplot()
    cols = min(4, len(learned))
    rows = -(-len(learned) // cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.4 * cols, 2.5 * rows + 0.6), sharex=True, sharey=True, squeeze=False
    )
    for ax, (name, row) in zip(axes.flat, learned, strict=False):
        curves = row.curves or []
        col = COLOURS.get(name, "tab:gray")
        for c in curves:
            ax.plot(np.array(c["timesteps"]) / 1000, c["satisfied_last50"], color=col, lw=1)
        above = sum(max(c["satisfied_last50"], default=0) > 0 for c in curves)
        ax.axhline(LEARNED_AT, color="black", ls=":", lw=1)
        ax.set_title(f"{name}: above 0 on {above} of {len(curves)} seeds", fontsize=8)
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(learned) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("training steps (thousands)", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("satisfied, last 50 episodes", fontsize=8)
    title = (
        f"{res.env_id}: learning curve of every training seed "
        f"({res.settings.timesteps:,} steps per seed)"
    )
    return _save(fig, title, path)


__all__ = ["cost_plot", "curve_plot", "profile_plot", "seed_plot"]
