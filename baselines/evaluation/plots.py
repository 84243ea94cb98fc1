"""The comparison's pictures: learning curves, violations during training, trajectories."""

from __future__ import annotations

import textwrap
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from baselines.agents.ppo import read_training_log
from baselines.evaluation.formatting import fmt_pct
from baselines.evaluation.metrics import Trajectory
from baselines.evaluation.rows import PolicyRow, RowTable

WINDOW = 50
"""Training episodes in the moving window of the learning curves."""

COLOURS = {
    "certified": "black",
    "random": "tab:gray",
    "ppo-mlp": "tab:blue",
    "ppo-framestack": "tab:orange",
    "ppo-lstm": "tab:green",
    "ppo-privileged": "tab:purple",
    "ppo-fullstate": "tab:brown",
    "ppo-shielded": "tab:red",
    "ppo-mlp+shaping": "tab:cyan",
    "ppo-framestack+shaping": "gold",
    "ppo-lstm+shaping": "tab:olive",
    "ppo-fullstate+shaping": "tab:pink",
    "ppo-belief": "darkblue",
    "ppo-shielded-mlp": "darkred",
    "ppo-lagrangian": "teal",
    "shielded-random": "salmon",
}


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the file-only Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _curve(log: dict[str, np.ndarray], key: str, grid: np.ndarray) -> np.ndarray:
    """Moving mean of ``key`` over the last :data:`WINDOW` training episodes, at ``grid``."""
    t, v = log["timesteps"], log[key]
    out = np.full(len(grid), np.nan)
    for j, g in enumerate(grid):
        n = int(np.searchsorted(t, g, side="right"))
        if n:
            out[j] = v[max(0, n - WINDOW) : n].mean()
    return out


def _cumulative(log: dict[str, np.ndarray], key: str, grid: np.ndarray) -> np.ndarray:
    t, v = log["timesteps"], log[key]
    out = np.zeros(len(grid))
    for j, g in enumerate(grid):
        n = int(np.searchsorted(t, g, side="right"))
        out[j] = v[n - 1] if n else 0.0
    return out


def _learned(result: RowTable) -> list[tuple[str, list[dict[str, np.ndarray]]]]:
    out = []
    for name, row in result.policies.items():
        if row.kind != "learned":
            continue
        logs = []
        for p in row.training.logs if row.training else []:
            try:
                logs.append(read_training_log(p))
            except OSError:
                continue
        out.append((name, [lg for lg in logs if len(lg["timesteps"])]))
    return out


def _certified_label(result: RowTable) -> tuple[PolicyRow | None, str]:
    row = result.policies.get("certified")
    if row is None:
        return None, "certified: not run"
    if not row.available:
        return None, "certified: not available (see compare.json)"
    return row, "certified controller (no training)"


def learning_curves(result: RowTable, path: Path) -> None:
    """Training-episode satisfaction and return against timesteps; the certified controller's
    evaluated level as a horizontal line."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        _learning_curves(result, path)


def _learning_curves(result: RowTable, path: Path) -> None:
    plt = pyplot()
    grid = np.linspace(0, result.settings.timesteps, 60)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    cert, cert_label = _certified_label(result)
    for ax, key, metric, title in (
        (axes[0], "satisfied", "satisfaction_rate", "task satisfaction (training episodes)"),
        (axes[1], "return", "mean_return", "episode return (training episodes)"),
    ):
        for name, logs in _learned(result):
            if not logs:
                continue
            curves = np.array([_curve(lg, key, grid) for lg in logs])
            mean = np.nanmean(curves, axis=0) if np.isfinite(curves).any() else curves[0]
            c = COLOURS.get(name)
            ax.plot(grid, mean, label=f"{name} ({len(logs)} seeds)", color=c)
            if len(logs) > 1:
                ax.fill_between(
                    grid,
                    np.nanmin(curves, 0),
                    np.nanmax(curves, 0),
                    color=c,
                    alpha=0.15,
                    linewidth=0,
                )
        if cert is not None:
            ax.axhline(cert.metrics[metric], color="black", ls="--", label=cert_label)
        else:
            ax.plot([], [], color="black", ls="--", label=cert_label)
        rnd = result.policies.get("random")
        if rnd and rnd.available:
            ax.axhline(rnd.metrics[metric], color="tab:gray", ls=":", label="random policy")
        ax.set_xlabel("training timesteps")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(-0.05, 1.05)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=8)
    fig.suptitle(
        f"{result.env_id}: learning curves (moving mean over {WINDOW} episodes; "
        "band: min-max over seeds)"
    )
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _cumulative_cost(log: dict[str, np.ndarray], grid: np.ndarray) -> np.ndarray:
    """Cumulative training cost (sum of ``info['cost']``) reached by each step of ``grid``."""
    t, c = log["timesteps"], np.cumsum(log["cost"])
    n = np.searchsorted(t, grid, side="right")
    return np.where(n > 0, c[np.maximum(n - 1, 0)], 0.0)


def training_violations(result: RowTable, path: Path) -> None:
    """Cumulative training cost against environment steps, one line per policy (the
    Safety-Gymnasium convention; here a cost of 1 is one violation, which ends the episode)."""
    plt = pyplot()
    grid = np.linspace(0, result.settings.timesteps, 80)
    fig, ax = plt.subplots(figsize=(8, 4.6))
    for name, logs in _learned(result):
        if not logs:
            continue
        curves = np.array([_cumulative_cost(lg, grid) for lg in logs])
        c = COLOURS.get(name)
        ls = "-" if curves[:, -1].max() > 0 else (0, (4, 2))
        ax.plot(
            grid,
            curves.mean(0),
            label=f"{name} (mean of {len(logs)} seeds)",
            color=c,
            ls=ls,
            lw=2 if "shielded" in name else 1.5,
        )
        if len(logs) > 1:
            ax.fill_between(grid, curves.min(0), curves.max(0), color=c, alpha=0.15, linewidth=0)
    cert, label = _certified_label(result)
    if cert is not None:
        ax.plot(
            grid,
            np.zeros_like(grid),
            color="black",
            ls=":",
            label="certified: 0 (no training, correct by construction)",
        )
    else:  # no line for a controller that does not exist
        ax.plot([], [], color="black", ls=":", label=label)
    ax.set_xlabel("environment steps during training (per seed)")
    ax.set_ylabel("cumulative cost (violations)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(
        f"{result.env_id}: cumulative training cost (band: min-max over seeds)", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def find_problem(env: Any) -> Any:
    """The :class:`synthesis.problem.ControlProblem` an environment poses, if it exposes one."""
    u = getattr(env, "unwrapped", env)
    for name in ("control_problem", "problem"):
        p = getattr(u, name, None)
        if callable(p):
            try:
                p = p()
            except TypeError:
                p = None
        if p is not None and hasattr(p, "predicates"):
            return p
    return None


def _colour(name: str, i: int) -> Any:
    from matplotlib import colors

    if colors.is_color_like(name):
        return name
    return f"C{i % 10}"


def draw_layout(ax: Any, problem: Any) -> None:
    """Tiles, predicate regions and the arena of a control problem on ``ax``."""
    from matplotlib.patches import Rectangle

    sensor = problem.sensor
    if hasattr(sensor, "tiles"):
        for box, ci in sensor.tiles:
            ax.add_patch(
                Rectangle(
                    box.lo[:2],
                    box.hi[0] - box.lo[0],
                    box.hi[1] - box.lo[1],
                    color=_colour(sensor.colours[ci], ci),
                    alpha=0.35,
                    linewidth=0,
                )
            )
    styles = {"obstacle": dict(facecolor="black", edgecolor="black", alpha=0.9)}
    for i, (prop, boxes) in enumerate(sorted(problem.predicates.items())):
        st = styles.get(
            prop, dict(facecolor="none", edgecolor=f"C{(i + 3) % 10}", hatch="//", linewidth=1.5)
        )
        for j, box in enumerate(boxes):
            ax.add_patch(
                Rectangle(
                    box.lo[:2],
                    box.hi[0] - box.lo[0],
                    box.hi[1] - box.lo[1],
                    label=prop if j == 0 else None,
                    **st,
                )
            )
    arena = problem.arena()
    ax.add_patch(
        Rectangle(
            arena.lo,
            arena.hi[0] - arena.lo[0],
            arena.hi[1] - arena.lo[1],
            facecolor="none",
            edgecolor="black",
            linewidth=1.5,
        )
    )
    pad = 0.03 * max(arena.hi[0] - arena.lo[0], arena.hi[1] - arena.lo[1])
    ax.set_xlim(arena.lo[0] - pad, arena.hi[0] + pad)
    ax.set_ylim(arena.lo[1] - pad, arena.hi[1] + pad)


def trajectories_plot(
    result: RowTable,
    trajectories: dict[str, list[Trajectory]],
    path: Path,
    env_id: str,
    env_kwargs: dict[str, Any] | None = None,
) -> None:
    """The first evaluation episodes of every policy drawn on the layout."""
    import gymnasium as gym

    import abocd_gym  # noqa: F401

    plt = pyplot()
    env = gym.make(env_id, **(env_kwargs or {}))
    problem = find_problem(env)
    background = None
    if problem is None:
        try:
            env2 = gym.make(env_id, render_mode="rgb_array", **(env_kwargs or {}))
            env2.reset(seed=0)
            background = env2.render()
            env2.close()
        except Exception:  # noqa: BLE001 - a picture without background is still useful
            background = None
    env.close()
    names = list(result.policies)
    seed0 = int(result.settings.eval_seed)
    legend: dict[str, Any] = {}
    n = len(names)
    cols = min(n, 3)
    rows_ = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows_, cols, figsize=(4.2 * cols, 4.2 * rows_), squeeze=False)
    for k, name in enumerate(names):
        ax = axes[k // cols][k % cols]
        row = result.policies[name]
        if problem is not None:
            draw_layout(ax, problem)
        elif background is not None:
            ax.imshow(background)
        label = name + (" (privileged)" if row.privileged else "")
        if not row.available:
            ax.set_title(f"{label}\nnot available", fontsize=9)
            ax.text(
                0.5,
                0.5,
                textwrap.fill(row.reason or "", 40),
                transform=ax.transAxes,
                ha="center",
                va="center",
                fontsize=7,
                bbox={"facecolor": "white", "alpha": 0.85},
            )
        else:
            m = row.metrics
            ax.set_title(
                f"{label}\nsat {fmt_pct(m['satisfaction_rate'])}%, "
                f"viol {fmt_pct(m['violation_rate'])}%, cycles {m['mean_cycles']:.1f}",
                fontsize=9,
            )
            for i, tr in enumerate(trajectories.get(name, [])):
                p = np.asarray(tr)
                if len(p) == 0 or background is not None:
                    continue
                legend[f"evaluation episode {i + 1} (reset seed {seed0 + i})"] = ax.plot(
                    p[:, 0], p[:, 1], lw=1.0, color=f"C{i}", alpha=0.9
                )[0]
                ax.plot(p[0, 0], p[0, 1], "o", color=f"C{i}", ms=4)
                ax.plot(p[-1, 0], p[-1, 1], "x", color=f"C{i}", ms=6)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    for k in range(n, rows_ * cols):
        axes[k // cols][k % cols].axis("off")
    if legend:
        from matplotlib.lines import Line2D

        handles = list(legend.values()) + [
            Line2D([], [], color="black", marker="o", ls="", ms=4, label="start"),
            Line2D([], [], color="black", marker="x", ls="", ms=6, label="end"),
        ]
        labels = list(legend) + ["start", "end"]
        fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 5), fontsize=8)
    fig.suptitle(
        f"{env_id}: first evaluation episodes of every policy (same seeds for all; "
        "deterministic actions)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_all(
    result: RowTable,
    trajectories: dict[str, list[Trajectory]],
    out: Path,
    env_id: str,
    env_kwargs: dict[str, Any] | None = None,
) -> dict[str, str]:
    """Write every plot into ``out``; returns ``{plot: file name}``."""
    files = {
        "learning_curves": "learning_curves.png",
        "training_violations": "training_violations.png",
        "trajectories": "trajectories.png",
    }
    learning_curves(result, out / files["learning_curves"])
    training_violations(result, out / files["training_violations"])
    trajectories_plot(result, trajectories, out / files["trajectories"], env_id, env_kwargs)
    return files


__all__ = [
    "COLOURS",
    "draw_layout",
    "find_problem",
    "learning_curves",
    "pyplot",
    "training_violations",
    "trajectories_plot",
    "write_all",
]
