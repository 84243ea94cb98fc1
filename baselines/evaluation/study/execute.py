"""One study run, in a worker process or a Ray task: train or synthesize, evaluate, record.

:func:`execute` takes a :class:`StudyJob` and returns a :class:`RunOutcome`; the record (a JSON
document, :mod:`baselines.evaluation.study.records`) is written by :func:`store_run`, here or,
for a Ray task on another machine, by the driver the outcome is sent back to. The trained
models and the synthesized controller live in the scratch directory (not committed); a
controller file under :data:`CONTROLLER_COMMIT_LIMIT` bytes is copied next to the records.
"""

from __future__ import annotations

import hashlib
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from baselines.agents.ppo import PRIVILEGED, split_variant, training_env_kwargs
from baselines.agents.random import RandomPolicy
from baselines.evaluation.eval_cache import EvalSpec, Evaluation, cached_eval
from baselines.evaluation.files import write_atomic, write_bytes_atomic
from baselines.evaluation.floor_hyper import floor_hyper
from baselines.evaluation.metrics import Trajectory
from baselines.evaluation.provenance import machine, utc_now, versions
from baselines.evaluation.study.digest import eval_settings, run_config
from baselines.evaluation.study.plan import Run, StudySettings
from baselines.evaluation.study.records import CONTROLLER_FILE, RECORD_SCHEMA

CONTROLLER_COMMIT_LIMIT = 1_000_000
"""Controller files up to this many bytes are copied next to the records (committed)."""
CURVE_POINTS = 40
"""Samples of the training-cost curve a record keeps."""
TRAJECTORIES = 3
"""Evaluation episodes whose positions a record keeps (of the first training seed)."""

Record = dict[str, Any]
"""A study record: the JSON document written to disk."""


@dataclass(frozen=True)
class StudyJob:
    """One run to do: where its record goes (``root``), its scratch directory, the digest it
    records; ``send_back`` (a Ray task) returns the record instead of writing it."""

    run: Run
    settings: StudySettings
    root: str
    scratch: str
    digest: str
    send_back: bool = False


@dataclass(frozen=True)
class RunOutcome:
    """A finished run: its ``record``, or the ``error`` (a traceback) that stopped it. ``files``
    are the record's companion files by name, present when the record was sent back."""

    name: str
    ok: bool
    record: Record | None = None
    error: str | None = None
    files: dict[str, bytes] = field(default_factory=dict)


def execute(job: StudyJob) -> RunOutcome:
    """Run ``job`` and (unless ``job.send_back``) write its record; failures write none."""
    run = job.run
    try:
        import torch

        torch.set_num_threads(1)
        doc, files = _execute(run, job.settings, Path(job.scratch).resolve(), job.digest)
        if not job.send_back:
            store_run(Path(job.root), run, doc, files)
    except Exception:  # noqa: BLE001 - reported by the driver, the run stays to do
        return RunOutcome(run.name, False, error=traceback.format_exc(limit=6))
    return RunOutcome(run.name, True, doc, files=files if job.send_back else {})


def store_run(root: Path, run: Run, doc: Record, files: dict[str, bytes]) -> None:
    """Write a finished run under ``root``: its companion ``files`` (the controller copy) first,
    each atomically, then the record itself, so that a record never names a missing file."""
    folder = Path(root) / run.env_id
    for name, data in files.items():
        if Path(name).name != name:
            raise ValueError(f"{run.name}: refusing a companion file path {name!r}")
        write_bytes_atomic(folder / name, data)
    write_atomic(run.record_path(root), doc)


def _execute(
    run: Run, s: StudySettings, scratch: Path, digest: str
) -> tuple[Record, dict[str, bytes]]:
    """The run itself: its record and its companion files (by name), nothing written to the
    study directory."""
    t0 = time.perf_counter()
    load0 = list(os.getloadavg())
    started = utc_now()
    doc: Record = {
        "schema": RECORD_SCHEMA,
        "env_id": run.env_id,
        "row": run.row,
        "variant": run.variant,
        "seed": run.seed,
        "kind": run.kind,
        "digest": digest,
        "digest_parts": run_config(run, s),
        "available": True,
        "reason": None,
        "settings": {**eval_settings(s), "budget": s.budget.name, "timesteps": s.budget.timesteps},
    }
    base = scratch / run.env_id
    spec = EvalSpec(run.env_id, s.budget.episodes, s.eval_seed, s.k_cycles, s.kwargs)
    traj_n = TRAJECTORIES if run.seed in (None, s.budget.seeds[0]) else 0
    files: dict[str, bytes] = {}
    if run.kind == "learned":
        evals = _learned(run, s, base, spec, traj_n, doc)
    elif run.kind == "certified":
        evals = _certified(run, s, base, spec, traj_n, doc, files)
    elif run.kind == "shielded-random":
        from baselines.agents.shielded_random import ShieldedRandomPolicy

        ev = cached_eval(
            base / "shielded-random" / "eval.json",
            run_config(run, s),
            lambda: ShieldedRandomPolicy(seed=0),
            spec,
            record_positions=traj_n,
            per_episode=True,
        )
        evals = {"deterministic": ev.summary}
        doc["trajectories"] = _rounded(ev.trajectories)
    else:
        ev = cached_eval(
            base / "random" / "eval.json",
            {"policy": "random"},
            lambda: RandomPolicy.for_env(run.env_id, s.kwargs, seed=0),
            spec,
            record_positions=traj_n,
            per_episode=True,
        )
        evals = {"deterministic": ev.summary}
        doc["trajectories"] = _rounded(ev.trajectories)
    doc.update(
        eval=evals,
        wall_time_s=round(time.perf_counter() - t0, 3),
        load_avg={"start": load0, "end": list(os.getloadavg())},
        machine=machine(),
        started_utc=started,
        finished_utc=utc_now(),
        versions=versions(torch=True),
    )
    return doc, files


def _learned(
    run: Run, s: StudySettings, base: Path, spec: EvalSpec, traj_n: int, doc: Record
) -> dict[str, dict[str, Any]]:
    """Train one variant on one seed and evaluate it both ways; fills ``doc`` in."""
    assert run.variant is not None and run.seed is not None
    from baselines.agents.ppo import load_learned, train_ppo
    from synthesis.shield import ShieldError

    policy, shaped = split_variant(run.variant)
    hyper = floor_hyper(run.env_id, policy, s.budget.timesteps)
    tkw = training_env_kwargs(run.variant, s.kwargs, hyper.gamma)
    out = base / "ppo" / run.variant / f"seed{run.seed}"
    doc.update(
        privileged=policy in PRIVILEGED,
        shaped=shaped,
        training_env_kwargs=tkw,
        hyper=hyper.to_dict(),
    )
    try:
        tr = train_ppo(
            run.env_id,
            policy,
            s.budget.timesteps,
            run.seed,
            out,
            env_kwargs=tkw,
            hyper=hyper,
            progress=False,
            k_cycles=s.k_cycles,
        )
    except ShieldError as err:
        doc.update(available=False, reason=f"no certified shield: {err}")
        return {}
    tw = tr.summary.wall_time_s
    rate = round(tr.summary.timesteps / tw, 1) if tw else None
    doc["training"] = {
        **tr.summary.to_dict(),
        "cached": tr.cached,
        "steps_per_s": rate,
        "train_hash": tr.config["hash"],
    }
    doc["curve"] = training_curve(out / "training_log.csv")
    evals: dict[str, dict[str, Any]] = {}
    for mode, det in (("deterministic", True), ("stochastic", False)):
        ev = cached_eval(
            out / f"eval-{mode}.json",
            {"policy": run.name, "train_hash": tr.config["hash"]},
            lambda: load_learned(out, trust=True),  # trained here by this program
            spec,
            record_positions=traj_n if det else 0,
            deterministic=det,
            per_episode=True,
        )
        evals[mode] = ev.summary
        if det and ev.trajectories:
            doc["trajectories"] = _rounded(ev.trajectories)
    return evals


def _certified(
    run: Run,
    s: StudySettings,
    base: Path,
    spec: EvalSpec,
    traj_n: int,
    doc: Record,
    files: dict[str, bytes],
) -> dict[str, dict[str, Any]]:
    """Synthesize the certified controller and evaluate it; fills ``doc`` and ``files`` in."""
    from baselines.agents.certified import SynthesisJob, load_certified

    job = SynthesisJob(
        run.env_id,
        base / "certified",
        env_kwargs=s.kwargs,
        timeout_s=s.budget.synthesis_timeout_s,
    ).start()
    cert = job.wait()
    rep = cert.report or {}
    synthesis: dict[str, Any] = {
        "wall_time_s": cert.wall_time_s,
        "cached": cert.cached,
        "report": {k: rep[k] for k in rep if not isinstance(rep[k], (dict, list))},
    }
    doc["synthesis"] = synthesis
    if cert.policy is None or cert.path is None:
        doc.update(available=False, reason=cert.reason)
        return {}
    path = cert.path
    data = path.read_bytes()
    synthesis.update(controller_bytes=len(data), controller_sha256=hashlib.sha256(data).hexdigest())
    if len(data) <= CONTROLLER_COMMIT_LIMIT:
        files[CONTROLLER_FILE] = data
        synthesis["controller_file"] = CONTROLLER_FILE
    ev: Evaluation = cached_eval(
        base / "certified" / "eval.json",
        {"policy": "certified", "controller": synthesis["controller_sha256"]},
        lambda: load_certified(path, run.env_id, s.kwargs),
        spec,
        record_positions=traj_n,
        per_episode=True,
    )
    doc["trajectories"] = _rounded(ev.trajectories)
    return {"deterministic": ev.summary}


def training_curve(log_path: Path) -> dict[str, list[float]]:
    """Samples of the training-cost curve: cumulative violating episodes and steps, and the
    satisfied share of the last 50 episodes, against environment steps."""
    import numpy as np

    from baselines.agents.ppo import read_training_log

    log = read_training_log(log_path)
    n = len(log["timesteps"])
    if n == 0:
        return {
            "timesteps": [],
            "cum_violating_episodes": [],
            "cum_violation_steps": [],
            "satisfied_last50": [],
        }
    idx = np.unique(np.linspace(0, n - 1, min(n, CURVE_POINTS)).round().astype(int))
    sat = log["satisfied"]
    c = np.concatenate([[0.0], np.cumsum(sat)])
    last50 = [(c[i + 1] - c[max(0, i + 1 - 50)]) / min(50, i + 1) for i in idx]
    return {
        "timesteps": [int(log["timesteps"][i]) for i in idx],
        "cum_violating_episodes": [int(log["cum_violating_episodes"][i]) for i in idx],
        "cum_violation_steps": [int(log["cum_violation_steps"][i]) for i in idx],
        "satisfied_last50": [round(float(x), 4) for x in last50],
    }


def _rounded(trajs: list[Trajectory]) -> list[Trajectory]:
    """Trajectory positions to 1 mm (the records stay small)."""
    return [[[round(float(x), 3) for x in p] for p in t] for t in trajs]


__all__ = [
    "CONTROLLER_COMMIT_LIMIT",
    "RunOutcome",
    "StudyJob",
    "execute",
    "store_run",
    "training_curve",
]
