"""Learning curves of PPO runs from their training logs: cycles and satisfied share against steps.

    python scripts/plot_learning_curves.py "seed 0=RUN_DIR_0" "seed 1=RUN_DIR_1" \
        --out docs/img/learning_curves_1m.png --json docs/img/learning_curves_1m.json

Each argument is ``LABEL=RUN_DIR`` (a directory with ``training_log.csv``, as ``train_ppo``
writes it). The training episodes are grouped into bins of ``--bin`` environment steps (by the
step at which they end); per bin the plot shows the mean completed cycles per episode, the share
of satisfied episodes (no violation, >= the task's cycles) and the share of violating ones.
``--json`` writes the same bins as numbers, so a note can quote them.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def binned(log: dict[str, np.ndarray], bin_steps: int) -> dict[str, list[float]]:
    """Per bin of ``bin_steps`` steps: its end, episodes, mean cycles, satisfied and violating
    shares (bins without an episode are left out)."""
    t = log["timesteps"]
    out: dict[str, list[float]] = {
        "steps": [],
        "episodes": [],
        "cycles": [],
        "satisfied": [],
        "violating": [],
    }
    if len(t) == 0:
        return out
    edges = np.arange(0, t.max() + bin_steps, bin_steps)
    for lo in edges:
        m = (t > lo) & (t <= lo + bin_steps)
        if not m.any():
            continue
        out["steps"].append(int(lo + bin_steps))
        out["episodes"].append(int(m.sum()))
        out["cycles"].append(round(float(log["cycles"][m].mean()), 4))
        out["satisfied"].append(round(float(log["satisfied"][m].mean()), 4))
        out["violating"].append(round(float((log["violation_steps"][m] > 0).mean()), 4))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("runs", nargs="+", metavar="LABEL=RUN_DIR")
    p.add_argument("--bin", type=int, default=50_000, help="steps per bin (default 50,000)")
    p.add_argument("--out", type=Path, required=True, help="the PNG to write")
    p.add_argument("--json", type=Path, help="also write the bins as JSON")
    p.add_argument("--title", default="learning curves from the training logs")
    args = p.parse_args(argv)
    from baselines.agents.ppo import read_training_log
    from baselines.evaluation.plots import pyplot

    if args.bin < 1:
        p.error("--bin must be >= 1")
    curves: dict[str, dict[str, list[float]]] = {}
    for spec in args.runs:
        label, sep, run_dir = spec.rpartition("=")
        if not sep or not label:
            p.error(f"{spec!r}: expected LABEL=RUN_DIR")
        log_path = Path(run_dir) / "training_log.csv"
        try:
            log = read_training_log(log_path)
        except (OSError, KeyError, ValueError) as err:
            print(f"plot_learning_curves: {log_path}: cannot read it ({err})", file=sys.stderr)
            return 2
        curves[label] = binned(log, args.bin)
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2), sharex=True)
    for label, c in curves.items():
        x = np.array(c["steps"]) / 1000
        axes[0].plot(x, c["cycles"], marker=".", label=label)
        axes[1].plot(x, c["satisfied"], marker=".", label=label)
        axes[2].plot(x, c["violating"], marker=".", label=label)
    for ax, ylab in zip(
        axes,
        ("cycles per training episode", "satisfied share", "violating share"),
        strict=True,
    ):
        ax.set_xlabel(f"training steps (thousands; bins of {args.bin:,})")
        ax.set_ylabel(ylab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(args.title, fontsize=10)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=100)
    if args.json:
        args.json.write_text(json.dumps({"bin_steps": args.bin, "curves": curves}, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
