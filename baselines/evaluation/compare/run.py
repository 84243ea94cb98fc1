"""The comparison: the certified controller against the PPO variants and a random policy.

:func:`run_compare` synthesizes (or loads) the certified controller, trains (or loads) every PPO
variant for every seed, evaluates all policies with the one harness on the same seeded episodes,
prints a table and writes ``compare.json`` (:mod:`baselines.evaluation.compare.result`) and the
plots to the output directory. Everything it computes is cached under the output directory,
keyed by a hash of its configuration: a rerun with the same settings trains and synthesizes
nothing.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import Any

from baselines.agents.certified import Certified, SynthesisJob, given_controller
from baselines.agents.ppo import (
    SHIELDED,
    cached_run,
    split_variant,
    training_config,
)
from baselines.agents.ppo import training_env_kwargs as train_kwargs
from baselines.evaluation.behaviour_ids import SHIELD_ID
from baselines.evaluation.compare.config import CompareConfig
from baselines.evaluation.compare.jobs import (
    EvalJob,
    Evaluated,
    Trained,
    TrainJob,
    eval_job,
    train_job,
)
from baselines.evaluation.compare.result import CompareSettings, Comparison
from baselines.evaluation.compare.rows import (
    certified_row,
    learned_row,
    random_row,
    shielded_random_row,
    train_key,
)
from baselines.evaluation.files import json_default
from baselines.evaluation.floor_hyper import floor_hyper
from baselines.evaluation.formatting import fmt_value
from baselines.evaluation.metrics import Trajectory
from baselines.evaluation.parallel import default_workers, run_jobs
from baselines.evaluation.provenance import versions
from baselines.evaluation.table import render_table, unavailable_notes

TRAJECTORIES = 3
"""Evaluation episodes whose positions are drawn (of the first training seed)."""


def run_compare(config: CompareConfig, console: Any = None) -> Comparison:
    """Run the whole comparison; returns the result (also written as ``compare.json``).

    Synthesis runs in a background subprocess while the PPO variants train in
    ``config.workers`` processes (default: one per core); then every policy is evaluated on the
    same seeded episodes (``reset(seed=eval_seed + i)``). With ``config.ray`` (a Ray cluster
    address, or ``"local"``) the training and evaluation jobs run as Ray tasks instead
    (``pip install abocd[ray]``).
    """
    import abocd_gym  # noqa: F401  (fail early on an unknown environment id)

    console = console or _console()
    workers = default_workers() if config.workers is None else max(1, config.workers)
    out = config.out
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    check_env(config.env_id, config.env_kwargs)

    synthesis, cert = _start_certified(config, console)  # 1. in the background
    t_train = time.perf_counter()
    train_jobs = _train_jobs(config)  # 2. every variant and seed
    trained = _train(config, train_jobs, workers, console)
    train_wall = time.perf_counter() - t_train
    if synthesis is not None:  # 3.
        cert = synthesis.wait()
    _report_certified(cert, console)
    evals = _evaluate(config, cert, train_jobs, trained, workers, console)  # 4.

    policies = {}  # 5. the rows
    trajectories: dict[str, list[Trajectory]] = {}
    if cert is not None:
        policies["certified"] = certified_row(cert, evals)
        if cert.policy is not None:
            trajectories["certified"] = evals["certified"].evaluation.trajectories
    for variant in config.budget.policies:
        name = f"ppo-{variant}"
        policies[name] = row = learned_row(variant, config, trained, evals)
        if row.available:
            first = train_key(variant, config.budget.seeds[0])
            trajectories[name] = evals[first].evaluation.trajectories
    if config.budget.shielded:
        policies["shielded-random"] = shielded_random_row(evals, _no_shield(train_jobs, trained))
        if "shielded-random" in evals:
            trajectories["shielded-random"] = evals["shielded-random"].evaluation.trajectories
    policies["random"] = random_row(evals)
    trajectories["random"] = evals["random"].evaluation.trajectories

    result = Comparison(
        env_id=config.env_id,
        budget=config.budget.name,
        settings=_settings(config, workers),
        policies=policies,
        training_wall_time_s=round(train_wall, 3),
        versions=versions(),
    )
    if config.plots:
        from baselines.evaluation import plots

        result.plots = plots.write_all(result, trajectories, out, config.env_id, config.env_kwargs)
    result.wall_time_s = round(time.perf_counter() - t_start, 3)
    doc = result.to_dict()
    (out / "compare.json").write_text(json.dumps(doc, indent=2, default=json_default) + "\n")
    console.print(render_table(result))
    for line in unavailable_notes(result):
        console.print(line)
    console.print(
        f"wrote {out / 'compare.json'}"
        + (f" and {len(result.plots)} plots" if result.plots else "")
        + f" in {result.wall_time_s:.0f} s"
    )
    return result


def _console() -> Any:
    from rich.console import Console

    console = Console()
    return console if console.is_terminal else Console(width=120)


def check_env(env_id: str, env_kwargs: dict[str, Any] | None) -> None:
    """``ValueError`` naming the problem when ``gym.make(env_id, **env_kwargs)`` fails."""
    import gymnasium as gym

    try:
        gym.make(env_id, **(env_kwargs or {})).close()
    except gym.error.Error as err:
        known = sorted(k for k in gym.registry if k.startswith("ABoCD"))
        raise ValueError(f"unknown environment {env_id!r} ({err}); known: {known}") from None
    except TypeError as err:
        raise ValueError(f"bad --env-kwargs for {env_id}: {err}") from None


def _start_certified(
    config: CompareConfig, console: Any
) -> tuple[SynthesisJob | None, Certified | None]:
    """The given controller, or its synthesis started in the background (or neither)."""
    if not config.certified:
        return None, None
    if config.controller_path is not None:
        return None, given_controller(config.controller_path, config.env_id, config.env_kwargs)
    budget = config.budget
    console.print(
        f"[bold]certified controller[/bold]: synthesizing for {config.env_id} in the "
        f"background (limit {budget.synthesis_timeout_s:.0f} s)"
    )
    job = SynthesisJob(
        config.env_id,
        config.out / "certified",
        timeout_s=budget.synthesis_timeout_s,
        env_kwargs=config.env_kwargs,
        use_cache=config.use_cache,
    ).start()
    if job.cached is not None:
        console.print("  (cached)")
    return job, None


def _report_certified(cert: Certified | None, console: Any) -> None:
    if cert is None:
        return
    if cert.policy is None:
        console.print(f"  certified controller not available: {cert.reason}")
        return
    console.print(
        f"  certified controller ready ({fmt_value(cert.wall_time_s, digits=1)} s"
        + (", cached" if cert.cached else "")
        + ")"
    )


def _train_jobs(config: CompareConfig) -> list[TrainJob]:
    b = config.budget
    hyper = {v: floor_hyper(config.env_id, split_variant(v)[0], b.timesteps) for v in b.policies}
    return [
        TrainJob(
            key=train_key(v, seed),
            env_id=config.env_id,
            variant=v,
            policy=split_variant(v)[0],
            timesteps=b.timesteps,
            seed=seed,
            out_dir=str(config.out / "ppo" / v / f"seed{seed}"),
            env_kwargs=train_kwargs(v, config.env_kwargs, hyper[v].gamma),
            progress=config.progress,
            k_cycles=config.k_cycles,
            use_cache=config.use_cache,
            hyper=hyper[v],
        )
        for v in b.policies
        for seed in b.seeds
    ]


def _train(
    config: CompareConfig, jobs: list[TrainJob], workers: int, console: Any
) -> dict[str, Trained]:
    """Every training run by key: cache hits read here, the others trained in ``workers``
    processes (the synthesis subprocess shares the cores meanwhile)."""
    if jobs:
        console.print(
            f"[bold]training[/bold] {len(jobs)} PPO runs "
            f"({config.budget.timesteps:,} steps each) ..."
        )
    trained: dict[str, Trained] = {}
    todo = []
    for j in jobs:
        cfg = training_config(
            j.env_id, j.policy, j.timesteps, j.seed, j.env_kwargs, j.hyper, k_cycles=j.k_cycles
        )
        hit = cached_run(j.out_dir, cfg) if config.use_cache else None
        if hit is None:
            todo.append(j)
        else:
            trained[j.key] = Trained(j.key, str(hit.out_dir), hit.config, hit.summary, True)
    todo.sort(key=lambda j: j.policy != "lstm")  # the slowest runs first: shorter makespan
    totals = {j.key: j.timesteps for j in todo} if config.progress else None
    for r in run_jobs(train_job, todo, workers, console, "training", totals, ray=config.ray):
        trained[r.key] = r
    for j in jobs:
        r = trained[j.key]
        if r.error is not None or r.summary is None:
            console.print(f"  {j.key}: {r.error}")
            continue
        sm = r.summary
        console.print(
            f"  {j.key}: {sm.timesteps:,} steps in {sm.wall_time_s:.1f} s"
            + (" (cached)" if r.cached else "")
            + f", {sm.violating_episodes} of {sm.episodes} training episodes "
            "violated the task"
        )
    return trained


def _no_shield(train_jobs: list[TrainJob], trained: dict[str, Trained]) -> str | None:
    """Why the shielded runs have no shield (``None`` when one of them had one)."""
    errors = [trained[j.key].error for j in train_jobs if j.policy in SHIELDED]
    return None if any(e is None for e in errors) else next((e for e in errors if e), None)


def _eval_jobs(
    config: CompareConfig,
    cert: Certified | None,
    train_jobs: list[TrainJob],
    trained: dict[str, Trained],
) -> list[EvalJob]:
    """The evaluations: the certified controller, every trained run with deterministic and
    with sampled actions, the random policy."""
    spec, cache = config.eval_spec, config.out / "eval"
    jobs = []
    if cert is not None and cert.policy is not None:
        digest = _file_digest(cert.path) if cert.path else "given"
        jobs.append(
            EvalJob(
                "certified",
                "certified",
                str(cert.path),
                str(cache / "certified.json"),
                {"policy": "certified", "controller": digest},
                spec,
                TRAJECTORIES,
            )
        )
    for j in train_jobs:
        r = trained[j.key]
        if r.error is not None:
            continue
        first = j.seed == config.budget.seeds[0]
        for mode, det in (("", True), ("-stochastic", False)):
            jobs.append(
                EvalJob(
                    j.key + mode,
                    "learned",
                    r.out_dir,
                    str(cache / f"{j.key}{mode}.json"),
                    {"policy": j.key, "train_hash": (r.config or {})["hash"], "deterministic": det},
                    spec,
                    TRAJECTORIES if first and det else 0,
                    deterministic=det,
                )
            )
    if config.budget.shielded and _no_shield(train_jobs, trained) is None:
        jobs.append(
            EvalJob(
                "shielded-random",
                "shielded-random",
                None,
                str(cache / "shielded-random.json"),
                {"policy": "shielded-random", "shield": SHIELD_ID},
                spec,
                TRAJECTORIES,
            )
        )
    jobs.append(
        EvalJob(
            "random",
            "random",
            None,
            str(cache / "random.json"),
            {"policy": "random"},
            spec,
            TRAJECTORIES,
        )
    )
    return jobs


def _evaluate(
    config: CompareConfig,
    cert: Certified | None,
    train_jobs: list[TrainJob],
    trained: dict[str, Trained],
    workers: int,
    console: Any,
) -> dict[str, Evaluated]:
    """Every evaluation by name, on the same seeded episodes."""
    jobs = _eval_jobs(config, cert, train_jobs, trained)
    b, seed = config.budget, config.eval_seed
    console.print(
        f"[bold]evaluating[/bold] {len(jobs)} policies x {b.episodes} "
        f"episodes (seeds {seed}..{seed + b.episodes - 1}) ..."
    )
    # worker processes pay off only for long evaluations (each starts in seconds)
    n = workers if b.episodes * len(jobs) >= 60 else 1
    return {r.name: r for r in run_jobs(eval_job, jobs, n, console, "evaluation", ray=config.ray)}


def _settings(config: CompareConfig, workers: int) -> CompareSettings:
    b = config.budget
    return CompareSettings(
        timesteps=b.timesteps,
        seeds=tuple(b.seeds),
        episodes=b.episodes,
        eval_seed=config.eval_seed,
        k_cycles=config.k_cycles,
        policies=tuple(b.policies),
        synthesis_timeout_s=b.synthesis_timeout_s,
        env_kwargs=config.env_kwargs or {},
        workers=workers,
        hyper={
            v: floor_hyper(config.env_id, split_variant(v)[0], b.timesteps).to_dict()
            for v in b.policies
        },
    )


def _file_digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


__all__ = ["check_env", "run_compare"]
