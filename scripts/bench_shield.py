"""Build time, check time, size and permissiveness of the safety shield, per environment.

    python scripts/bench_shield.py                                   # the three tile envs
    python scripts/bench_shield.py --envs ABoCD-PaperTiles-v0 --episodes 20
    python scripts/bench_shield.py --knowledge hull --envs ABoCD-Tiles-v0

For each environment: the representation the shield ended up with (``exact`` knowledge sets or
box ``hull``s, :func:`synthesis.shield.build_shield` with ``knowledge="auto"`` and the budget the
shielded PPO wrapper uses), its knowledge sets (explored, winning, reachable under the shield),
the share of inputs it allows over the reachable sets, the build and independent-check seconds,
then ``--episodes`` seeded episodes of a policy drawing uniformly among the allowed inputs
(shielded play as :class:`baselines.agents.shield.ShieldWrapper` does it): safety violations,
steps and the mean share of inputs allowed along the runs.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numpy as np

DEFAULT_ENVS = ("ABoCD-Tiles-v0", "ABoCD-NoisyPosition-v0", "ABoCD-PaperTiles-v0")
COLUMNS = (
    ("env", 24),
    ("repr", 5),
    ("sets", 7),
    ("winning", 7),
    ("reached", 7),
    ("allowed", 7),
    ("build_s", 7),
    ("check_s", 7),
    ("check", 5),
    ("enlarged", 8),
    ("episodes", 8),
    ("steps", 6),
    ("violations", 10),
    ("mask", 5),
)


def play(env_id: str, shield: object, episodes: int, seed: int) -> dict[str, float]:
    """Seeded episodes of a uniformly random policy inside ``shield``'s mask."""
    from abocd_gym.info import step_violation
    from synthesis.controller.refinement import quantizer_for
    from synthesis.shield import ShieldMonitor

    env = gym.make(env_id)
    quantize = quantizer_for(env.unwrapped.control_problem)
    monitor = ShieldMonitor(shield)
    rng = np.random.default_rng(seed)
    steps = violations = 0
    share = 0.0
    for ep in range(episodes):
        obs, _ = env.reset(seed=seed + ep)
        monitor.reset(quantize(obs))
        done = False
        while not done:
            mask = monitor.allowed()
            share += float(mask.mean())
            a = int(rng.choice(np.flatnonzero(mask)))
            obs, _, term, trunc, info = env.step(a)
            monitor.step(a, quantize(obs))
            violations += int(step_violation(info))
            steps += 1
            done = term or trunc
    env.close()
    return {"steps": steps, "violations": violations, "mask": share / max(steps, 1)}


def bench(env_id: str, knowledge: str, exact_sets: int, episodes: int, seed: int) -> dict:
    """One row of the table."""
    from synthesis.abstraction.problem_abstraction import abstract_problem
    from synthesis.shield import build_shield
    from synthesis.shield_check import check_shield

    system = abstract_problem(gym.make(env_id).unwrapped.control_problem)
    t0 = time.perf_counter()
    shield = build_shield(system, knowledge=knowledge, exact_sets=exact_sets)
    t1 = time.perf_counter()
    verdict = check_shield(system, shield, exact=shield.representation == "exact")
    t2 = time.perf_counter()
    row = {
        "env": env_id,
        "repr": shield.representation,
        "sets": shield.stats["knowledge_sets"],
        "winning": shield.stats["winning_sets"],
        "reached": verdict.reachable_sets,
        "allowed": verdict.checked_pairs / max(verdict.reachable_sets * system.n_inputs, 1),
        "build_s": t1 - t0,
        "check_s": t2 - t1,
        "check": "ok" if verdict.ok else "FAIL",
        "enlarged": verdict.enlarged,
        "episodes": episodes,
    }
    if not verdict.ok:
        print(f"{env_id}: {verdict.reason}")
    elif episodes:
        row.update(play(env_id, shield, episodes, seed))
    return row


def _cell(value: object, width: int) -> str:
    text = f"{value:.2f}" if isinstance(value, float) else str(value)
    return text.rjust(width)


def main(argv: list[str] | None = None) -> None:
    """Print the table for ``--envs``."""
    from baselines.agents.shield import EXACT_SETS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", default=",".join(DEFAULT_ENVS), help="comma-separated env ids")
    ap.add_argument("--knowledge", default="auto", choices=("auto", "exact", "hull"))
    ap.add_argument("--exact-sets", type=int, default=EXACT_SETS, help="auto's exact budget")
    ap.add_argument("--episodes", type=int, default=20, help="random shielded episodes per env")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    import abocd_gym  # noqa: F401

    print(f"load average {os.getloadavg()[0]:.2f} (1 min)")
    print(" ".join(name.rjust(w) for name, w in COLUMNS))
    for env_id in [e for e in args.envs.split(",") if e]:
        row = bench(env_id, args.knowledge, args.exact_sets, args.episodes, args.seed)
        print(" ".join(_cell(row.get(name, "-"), w) for name, w in COLUMNS), flush=True)


if __name__ == "__main__":
    main()
