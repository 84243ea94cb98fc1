"""One sweep run: train a variant with a named setting on one (environment, seed), evaluate it
on seeded episodes both ways, and write its record (a JSON document) as it finishes."""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from baselines.evaluation.sweep.settings import hyper_of

EVAL_SEED = 10_000
"""Episode ``i`` of a sweep run's evaluation starts from ``reset(seed=EVAL_SEED + i)``."""
EVAL_METRICS = ("satisfaction_rate", "violation_rate", "mean_cycles", "mean_return")
"""The harness metrics a sweep record keeps."""


def run_key(setting: str, env_id: str, seed: int, timesteps: int, shaping: float) -> str:
    """``<setting>[+shaping<c>]/<env id>/seed<k>/<timesteps>``: a run's key in the sweep."""
    shaped = f"+shaping{shaping:g}" if shaping else ""
    return f"{setting}{shaped}/{env_id}/seed{seed}/{timesteps}"


@dataclass(frozen=True)
class SweepJob:
    """One (setting, environment, seed) to train and evaluate; ``scratch`` receives the model,
    ``record`` the record."""

    key: str
    setting: str
    env_id: str
    seed: int
    policy: str
    timesteps: int
    episodes: int
    shaping: float
    scratch: str
    record: str


def sweep_run(job: SweepJob) -> dict[str, Any]:
    """Train and evaluate one (setting, environment, seed); write its record; return it."""
    import torch

    from baselines.agents.ppo import load_learned, train_ppo, training_env_kwargs
    from baselines.evaluation.files import write_bytes_atomic
    from baselines.evaluation.harness import evaluate

    torch.set_num_threads(1)
    hyper = hyper_of(job.setting)
    # the shaping coefficient, and the cost mode for the Lagrangian variant (as the study trains it)
    shaping = {"distance_shaping": job.shaping} if job.shaping else {}
    env_kwargs = training_env_kwargs(job.policy, shaping, hyper.gamma) or None
    t0 = time.perf_counter()
    tr = train_ppo(
        job.env_id,
        job.policy,
        job.timesteps,
        job.seed,
        Path(job.scratch),
        env_kwargs=env_kwargs,
        hyper=hyper,
        progress=False,
    )
    pol = load_learned(tr.out_dir, trust=True)
    ev = {}
    for mode, det in (("deterministic", True), ("stochastic", False)):
        m = evaluate(pol, job.env_id, episodes=job.episodes, seed=EVAL_SEED, deterministic=det)
        ev[mode] = {k: m.summary()[k] for k in EVAL_METRICS}
    rec = {
        "env_id": job.env_id,
        "policy": job.policy,
        "timesteps": job.timesteps,
        "env_kwargs": env_kwargs or {},
        "setting": job.setting,
        "seed": job.seed,
        "hyper": hyper.to_dict(),
        "training": tr.summary.to_dict(),
        "evaluation_episodes": job.episodes,
        "evaluation_seed": EVAL_SEED,
        **ev,
        "wall_time_s": round(time.perf_counter() - t0, 1),
    }
    write_bytes_atomic(Path(job.record), (json.dumps(rec, indent=2) + "\n").encode())
    print(job.key, json.dumps(ev["deterministic"]), flush=True)
    return rec


__all__ = ["EVAL_METRICS", "EVAL_SEED", "SweepJob", "run_key", "sweep_run"]
