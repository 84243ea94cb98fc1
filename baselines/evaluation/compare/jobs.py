"""The comparison's jobs, each a picklable record run by a module-level function (in this
process, a worker process or a Ray task): training one PPO variant on one seed, evaluating one
policy."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from baselines.agents.ppo import Hyper, TrainingSummary, load_learned, train_ppo
from baselines.evaluation.eval_cache import EvalSpec, Evaluation, cached_eval
from baselines.evaluation.harness import Policy


@dataclass(frozen=True)
class TrainJob:
    """Train ``policy`` (the variant ``variant`` without its ``+shaping``) on one seed."""

    key: str  # "ppo-<variant>-seed<k>"
    env_id: str
    variant: str
    policy: str
    timesteps: int
    seed: int
    out_dir: str
    env_kwargs: dict[str, Any]
    progress: bool
    k_cycles: int
    use_cache: bool
    hyper: Hyper  # the floor's setting (:func:`baselines.evaluation.floor_hyper.floor_hyper`)


@dataclass(frozen=True)
class Trained:
    """A training job's outcome: the run directory, its ``config.json`` and summary, or the
    reason there is no model (``error``: the shielded variant without a certified shield)."""

    key: str
    out_dir: str | None = None
    config: dict[str, Any] | None = None
    summary: TrainingSummary | None = None
    cached: bool = False
    error: str | None = None


def train_job(job: TrainJob, queue: Any = None) -> Trained:
    """One training run (in a worker process when ``queue`` takes its progress reports)."""
    hook = None
    if queue is not None:
        key = job.key

        def hook(n: int) -> None:
            queue.put((key, n))

    from synthesis.shield import ShieldError

    try:
        tr = train_ppo(
            job.env_id,
            job.policy,
            job.timesteps,
            job.seed,
            job.out_dir,
            env_kwargs=job.env_kwargs,
            hyper=job.hyper,
            progress=job.progress and queue is None,
            k_cycles=job.k_cycles,
            use_cache=job.use_cache,
            progress_hook=hook,
        )
    except ShieldError as err:  # the shielded row is then "not available", with the reason
        return Trained(job.key, error=f"no certified shield: {err}")
    return Trained(job.key, str(tr.out_dir), tr.config, tr.summary, tr.cached)


@dataclass(frozen=True)
class EvalJob:
    """Evaluate one policy (``kind``: ``certified`` from a controller file, ``learned`` from a
    run directory, ``random``, ``shielded-random``) on ``spec``'s episodes, cached at ``cache``
    under ``key``."""

    name: str
    kind: str
    path: str | None
    cache: str
    key: dict[str, Any]
    spec: EvalSpec
    record_positions: int
    deterministic: bool = True


@dataclass(frozen=True)
class Evaluated:
    """An evaluation job's outcome."""

    name: str
    evaluation: Evaluation


def _policy(job: EvalJob) -> Policy:
    env_id, env_kwargs = job.spec.env_id, job.spec.env_kwargs
    if job.kind == "certified":
        from baselines.agents.certified import load_certified

        return load_certified(job.path, env_id, env_kwargs)
    if job.kind == "learned":
        # trained by this program into its own output directory: trusted
        return load_learned(job.path, trust=True)
    if job.kind == "shielded-random":
        from baselines.agents.shielded_random import ShieldedRandomPolicy

        return ShieldedRandomPolicy(seed=0)
    from baselines.agents.random import RandomPolicy

    return RandomPolicy.for_env(env_id, env_kwargs, seed=0)


def eval_job(job: EvalJob) -> Evaluated:
    """One evaluation (any policy kind), cached under ``job.cache``."""
    ev = cached_eval(
        Path(job.cache),
        job.key,
        lambda: _policy(job),
        job.spec,
        record_positions=job.record_positions,
        deterministic=job.deterministic,
    )
    return Evaluated(job.name, ev)


__all__ = ["EvalJob", "Evaluated", "TrainJob", "Trained", "eval_job", "train_job"]
