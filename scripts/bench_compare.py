"""The full comparison study: every environment of the suite, several seeds, long training.

    python scripts/bench_compare.py                      # budget "full" on every ABoCD env
    python scripts/bench_compare.py --envs ABoCD-Tiles-v0 --timesteps 100000 --seeds 0,1,2
    python scripts/bench_compare.py --ray auto             # the jobs as tasks on a Ray cluster
    python scripts/bench_compare.py --update-docs        # also rewrite the table in
                                                         # docs/comparison.md

Within an environment the training runs (every variant and seed) and then the evaluations run
in parallel worker processes (``--workers``, default one per core up to 4), or as Ray tasks on
a cluster with ``--ray ADDRESS`` (``pip install 'abocd[ray]'``; Ray is imported only then).
Each environment gets its own ``abocd compare`` run in ``OUT/<env id>/`` (cached, so an
interrupted study resumes where it stopped). The combined Markdown table goes to
``OUT/table.md``; with ``--update-docs`` it replaces the block between the markers
``<!-- bench:table:begin -->`` and ``<!-- bench:table:end -->`` of ``docs/comparison.md``,
and the trajectory pictures are copied to ``docs/img/`` (``comparison_trajectories.png``: the
first environment with a certified controller).
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BEGIN, END = "<!-- bench:table:begin -->", "<!-- bench:table:end -->"


def suite_envs() -> list[str]:
    """The registered ABoCD environment ids."""
    import gymnasium as gym

    import abocd_gym  # noqa: F401

    return sorted(k for k in gym.registry if k.startswith("ABoCD-"))


def main(argv: list[str] | None = None) -> int:
    from baselines.budgets import get_budget
    from baselines.compare import run_compare
    from baselines.table import markdown_table, unavailable_notes

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--envs", help="comma-separated environment ids (default: the whole suite)")
    p.add_argument("--budget", default="full")
    p.add_argument("--timesteps", type=int)
    p.add_argument("--seeds", help="comma-separated training seeds")
    p.add_argument("--episodes", type=int)
    p.add_argument("--synthesis-timeout", type=float)
    p.add_argument("--out", default="runs/bench", type=Path)
    p.add_argument("--workers", type=int,
                   help="worker processes per comparison: seeds and variants train in parallel "
                   "(default: one per core, at most 4)")
    p.add_argument("--ray", metavar="ADDRESS",
                   help="run the training and evaluation jobs as Ray tasks on this cluster "
                   "('local': start Ray here); needs pip install 'abocd[ray]'")
    p.add_argument("--policies", help="comma-separated PPO variants (default: the budget's; "
                   "'+shaping' after a name trains it with distance shaping)")
    p.add_argument("--privileged", action="store_true", help="add the privileged PPO variant")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--update-docs", action="store_true")
    args = p.parse_args(argv)

    envs = args.envs.split(",") if args.envs else suite_envs()
    seeds = [int(s) for s in args.seeds.split(",")] if args.seeds else None
    policies = args.policies.split(",") if args.policies else None
    budget = get_budget(args.budget, timesteps=args.timesteps, seeds=seeds,
                        episodes=args.episodes, synthesis_timeout_s=args.synthesis_timeout,
                        policies=policies)
    if args.privileged and "privileged" not in budget.policies:
        budget = get_budget(args.budget, timesteps=budget.timesteps, seeds=budget.seeds,
                            episodes=budget.episodes,
                            synthesis_timeout_s=budget.synthesis_timeout_s,
                            policies=(*budget.policies, "privileged"))
    sections: list[str] = []
    pictures: list[tuple[str, Path, bool]] = []
    t0 = time.perf_counter()
    for env_id in envs:
        out = args.out / env_id
        result = run_compare(env_id, out, budget, progress=not args.no_progress,
                             workers=args.workers, ray=args.ray)
        s = result["settings"]
        notes = "".join(f"\n- {n}" for n in unavailable_notes(result))
        sections.append(
            f"#### {env_id}\n\nBudget `{result['budget']}`: {s['episodes']} evaluation "
            f"episodes (seeds {s['eval_seed']}..{s['eval_seed'] + s['episodes'] - 1}), "
            f"satisfied = no violation and >= {s['k_cycles']} cycles; deterministic and "
            f"sampled actions, with the 95 % Wilson interval pooled over all episodes of "
            f"{len(s['seeds'])} training seed(s) in brackets and the range over seeds; "
            f"{s['timesteps']:,} PPO steps per seed.\n\n{markdown_table(result)}\n{notes}\n"
        )
        if result["plots"]:
            pictures.append((env_id, out / result["plots"]["trajectories"],
                             result["policies"].get("certified", {}).get("available", False)))
    table = "\n".join(sections)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "table.md").write_text(table)
    (args.out / "bench.json").write_text(json.dumps(
        {"envs": envs, "budget": budget.name, "wall_time_s": time.perf_counter() - t0}, indent=2))
    print(f"wrote {args.out / 'table.md'} ({time.perf_counter() - t0:.0f} s)")
    if args.update_docs:
        doc = ROOT / "docs" / "comparison.md"
        text = doc.read_text()
        if BEGIN not in text or END not in text:
            print(f"{doc} lacks the markers {BEGIN} / {END}", file=sys.stderr)
            return 1
        head, rest = text.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        doc.write_text(f"{head}{BEGIN}\n{table}\n{END}{tail}")
        img = ROOT / "docs" / "img"
        img.mkdir(exist_ok=True)
        for env_id, pic, _ in pictures:
            shutil.copy(pic, img / f"comparison_trajectories_{env_id}.png")
        # the picture the docs show: the first environment with a certified controller
        chosen = next((p for p in pictures if p[2]), pictures[0] if pictures else None)
        if chosen is not None:
            shutil.copy(chosen[1], img / "comparison_trajectories.png")
            lc = chosen[1].with_name("learning_curves.png")
            if lc.exists():
                shutil.copy(lc, img / "comparison_learning_curves.png")
        print(f"updated {doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
