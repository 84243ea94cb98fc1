"""The comparison: the certified controller against the PPO variants and a random policy.

:func:`run_compare` synthesizes (or loads) the certified controller, trains (or loads) every PPO
variant for every seed, evaluates all policies with the one harness on the same seeded episodes,
prints a table and writes ``compare.json`` and the plots to the output directory. Everything it
computes is cached under the output directory, keyed by a hash of its configuration: a rerun with
the same settings trains and synthesizes nothing.

``compare.json`` (schema ``abocd.compare/1``) has the keys

- ``schema``, ``env_id``, ``budget``, ``settings`` (``timesteps``, ``seeds``, ``episodes``,
  ``eval_seed``, ``k_cycles``, ``policies``, ``synthesis_timeout_s``, ``env_kwargs``),
- ``policies``: one entry per row of the table, keyed by name (``certified``, ``ppo-mlp``,
  ``ppo-framestack``, ``ppo-lstm``, ``ppo-privileged``, ``random``), each with ``kind``
  (``certified``/``learned``/``random``), ``privileged``, ``observation``, ``available``,
  ``reason`` (why it is not available, else ``null``), ``metrics`` (the means of
  :data:`baselines.harness.METRIC_NAMES`), ``ci95`` (t-interval half-widths over training seeds,
  ``null`` with one seed), ``violations`` (violating steps over all evaluation episodes),
  ``episodes``, ``per_seed`` (the harness summary per training seed), ``training``
  (``timesteps``, ``wall_time_s``, ``episodes``, ``violation_steps``, ``violating_episodes``
  summed over seeds, and ``per_seed``) or ``synthesis`` (``wall_time_s``, ``cached``, ``report``),
- ``plots``: file names of ``learning_curves``, ``training_violations``, ``trajectories``,
- ``wall_time_s``, ``versions``.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from baselines.harness import (
    DEFAULT_K_CYCLES,
    METRIC_NAMES,
    EvalMetrics,
    RandomPolicy,
    aggregate,
    evaluate,
)
from baselines.ppo import (
    FAIR_POLICIES,
    POLICIES,
    PRIVILEGED,
    cached_run,
    code_digest,
    config_hash,
    load_learned,
    read_training_log,
    train_ppo,
    training_config,
)

SCHEMA = "abocd.compare/1"
COMPARE_KEYS = ("schema", "env_id", "budget", "settings", "policies", "plots", "wall_time_s",
                "versions")
POLICY_KEYS = ("kind", "privileged", "observation", "available", "reason", "metrics", "ci95",
               "violations", "episodes", "per_seed")


@dataclass(frozen=True)
class Budget:
    """A named compute budget: how long to train, how many seeds, how many evaluation episodes."""

    name: str
    timesteps: int
    seeds: tuple[int, ...]
    episodes: int
    synthesis_timeout_s: float
    policies: tuple[str, ...] = FAIR_POLICIES
    description: str = ""


BUDGETS: dict[str, Budget] = {
    "smoke": Budget("smoke", 512, (0,), 3, 60.0, description="for tests: seconds"),
    "demo": Budget(
        "demo",
        timesteps=50_000,
        seeds=(0, 1),
        episodes=50,
        synthesis_timeout_s=180.0,
        description="about 10 minutes on 2 CPU cores",
    ),
    "full": Budget(
        "full",
        timesteps=300_000,
        seeds=(0, 1, 2, 3, 4),
        episodes=200,
        synthesis_timeout_s=3600.0,
        policies=POLICIES,
        description="about 2-3 hours per environment on 2 CPU cores (scripts/bench_compare.py)",
    ),
}


def get_budget(name: str, **overrides: Any) -> Budget:
    """The named budget with ``overrides`` (``None`` values are ignored)."""
    if name not in BUDGETS:
        raise ValueError(f"unknown budget {name!r}; known: {', '.join(BUDGETS)}")
    fields = {k: v for k, v in overrides.items() if v is not None}
    if "seeds" in fields:
        fields["seeds"] = tuple(int(s) for s in fields["seeds"])
    if "policies" in fields:
        fields["policies"] = tuple(fields["policies"])
        for p in fields["policies"]:
            if p not in POLICIES:
                raise ValueError(f"unknown PPO policy {p!r}; known: {', '.join(POLICIES)}")
    b = replace(BUDGETS[name], **fields)
    if b.timesteps < 1 or b.episodes < 1 or not b.seeds or b.synthesis_timeout_s <= 0:
        raise ValueError(
            f"budget {name!r} with overrides {fields}: timesteps and episodes must be >= 1, "
            "seeds non-empty and the synthesis limit positive"
        )
    return b


# --- the certified controller ------------------------------------------------------------------


@dataclass
class Certified:
    """The certified controller, or why there is none."""

    policy: Any | None
    reason: str | None
    wall_time_s: float | None = None
    cached: bool = False
    report: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None


def load_certified(
    path: str | Path,
    env_id: str,
    env_kwargs: dict[str, Any] | None = None,
    *,
    check_digest: bool = False,
) -> Any:
    """The certified controller in the controller file ``path`` (JSON; safe to load), refined
    to the environment's robot (Thm. 1) and ready for the harness (SB3-style ``predict``).
    ``check_digest`` rebuilds the abstraction and requires the file's digest (a controller file
    from elsewhere must be for exactly this abstraction)."""
    import gymnasium as gym

    import abocd_gym  # noqa: F401
    from baselines.plots import find_problem
    from synthesis import controller as ctl
    from synthesis import controller_file

    env = gym.make(env_id, **(env_kwargs or {}))
    try:
        for module in (controller_file, ctl):
            loader = getattr(module, "load_refined_controller", None)
            if callable(loader):
                return loader(path, env, check_digest=check_digest)
        problem = find_problem(env)
        if problem is None:
            raise ValueError(f"{env_id} does not expose its control problem")
        cf = controller_file.load_controller(path)
        return ctl.refined_controller_for(problem, cf.mealy, name="certified")
    finally:
        env.close()


def _certified_config(env_id: str, env_kwargs: dict[str, Any] | None, timeout_s: float) -> dict:
    return {"env_id": env_id, "env_kwargs": env_kwargs or {}, "timeout_s": timeout_s,
            "code": code_digest("synthesis", "abocd_gym")}  # fmt: skip


def _failure_reason(code: int | None, report: dict[str, Any], stderr: str) -> str:
    """Why ``abocd synthesize`` wrote no controller, from its report (else its stderr)."""
    if report.get("realizable") is False:
        why = (report.get("engine_report") or {}).get("reason")
        return "synthesis proved the task unrealizable on the abstraction" + (
            f" ({why})" if why else ""
        )
    if report.get("realizable") is True and not report.get("certified"):
        return "the synthesized controller failed the certificate check"
    if report and report.get("realizable") is None and "engine_report" in report:
        er = report.get("engine_report") or {}
        why = er.get("reason") or er.get("stop") or er.get("status") or "bound or timeout"
        enc = er.get("encoding") or []
        if enc and isinstance(enc[-1], dict) and "n" in enc[-1]:
            why += f" while trying {enc[-1]['n']} memory states"
        secs = report.get("seconds")
        return f"the synthesis engine gave up ({why}" + (f", {secs:.0f} s)" if secs else ")")
    tail = stderr.strip().splitlines()[-1:] or ["no output"]
    return f"synthesis failed (exit {code}): {tail[0][:200]}"


class SynthesisJob:
    """``abocd synthesize`` in a subprocess with a hard wall-clock limit, started in the
    background so that PPO training can run meanwhile. Outcomes (a controller, a timeout, a
    proof of unrealizability) are cached in ``out_dir`` by configuration hash; crashes and usage
    errors are not."""

    def __init__(
        self,
        env_id: str,
        out_dir: Path,
        *,
        timeout_s: float,
        env_kwargs: dict[str, Any] | None = None,
        use_cache: bool = True,
    ) -> None:
        self.env_id, self.out_dir, self.timeout_s = env_id, Path(out_dir), timeout_s
        self.env_kwargs = env_kwargs
        self.file = self.out_dir / "controller.json"
        self.report_file = self.out_dir / "report.json"
        self.meta_file = self.out_dir / "certified_config.json"
        self.cfg = _certified_config(env_id, env_kwargs, timeout_s)
        self.hash = config_hash(self.cfg)
        self.use_cache = use_cache
        self.proc: subprocess.Popen[str] | None = None
        self.killed = False
        self.cached: Certified | None = None
        self._t0 = 0.0

    def start(self) -> SynthesisJob:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        if self.use_cache and self.meta_file.exists():
            meta = _read_json(self.meta_file)
            if meta.get("hash") == self.hash:
                self.cached = self._from_meta(meta)
                if self.cached is not None:
                    return self
        for stale in (self.file, self.report_file, self.meta_file):
            stale.unlink(missing_ok=True)
        cmd = [sys.executable, "-m", "abocd.cli", "synthesize", self.env_id,
               "--out", str(self.file), "--report", str(self.report_file), "--quiet",
               "--timeout", f"{max(1.0, 0.9 * self.timeout_s):.1f}"]  # fmt: skip
        if self.env_kwargs:
            cmd += ["--env-kwargs", json.dumps(self.env_kwargs)]
        root = str(Path(__file__).resolve().parents[1])
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(
            [root, *filter(None, [os.environ.get("PYTHONPATH")])])}  # fmt: skip
        self._t0 = time.perf_counter()
        self._stderr = open(self.out_dir / "synthesize.log", "w")  # noqa: SIM115
        self.proc = subprocess.Popen(cmd, stdout=self._stderr, stderr=subprocess.STDOUT,
                                     text=True, env=env, cwd=root)  # fmt: skip
        self._finished: float | None = None
        self._watcher = threading.Thread(target=self._watch, daemon=True)
        self._watcher.start()
        return self

    def _watch(self) -> None:
        """Record when the subprocess ends (its wall time is the synthesis time); kill it at
        the limit."""
        assert self.proc is not None
        try:
            self.proc.wait(timeout=self.timeout_s)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            self.killed = True
        self._finished = time.perf_counter()

    def _from_meta(self, meta: dict[str, Any]) -> Certified | None:
        report = _read_json(self.report_file)
        wall = meta.get("wall_time_s")
        if meta.get("ok") and self.file.exists():
            try:
                pol = load_certified(self.file, self.env_id, self.env_kwargs)
            except Exception as err:  # noqa: BLE001 - reported in the table
                return Certified(None, f"cannot load {self.file}: {err}", wall, True, report)
            return Certified(pol, None, wall, True, report, self.file)
        if not meta.get("ok"):
            return Certified(None, meta.get("reason"), wall, True, report)
        return None

    def wait(self) -> Certified:
        if self.cached is not None:
            return self.cached
        assert self.proc is not None, "start() first"
        self._watcher.join()
        timed_out = self.killed
        code = None if timed_out else self.proc.returncode
        self._stderr.close()
        wall = (self._finished or time.perf_counter()) - self._t0
        report = _read_json(self.report_file)
        log = (self.out_dir / "synthesize.log").read_text(errors="replace")
        reason: str | None = None
        if timed_out:
            reason = f"synthesis did not finish within {self.timeout_s:.0f} s"
        elif code != 0 or not self.file.exists():
            reason = _failure_reason(code, report, log)
        pol = None
        if reason is None:
            try:
                pol = load_certified(self.file, self.env_id, self.env_kwargs)
            except Exception as err:  # noqa: BLE001
                reason = f"cannot load {self.file}: {err}"
        meta = {"hash": self.hash, **self.cfg, "ok": reason is None, "reason": reason,
                "wall_time_s": wall, "exit_code": code}  # fmt: skip
        # a timeout or a finished synthesis is an outcome worth caching; a crash or a usage
        # error (a missing command, a bad flag) is not
        if reason is None or timed_out or report:
            self.meta_file.write_text(json.dumps(meta, indent=2) + "\n")
        return Certified(pol, reason, wall, False, report, self.file if pol is not None else None)


def synthesize_certified(
    env_id: str,
    out_dir: Path,
    *,
    timeout_s: float,
    env_kwargs: dict[str, Any] | None = None,
    use_cache: bool = True,
    controller_path: str | Path | None = None,
) -> Certified:
    """Synthesize the certified controller (blocking), or load ``controller_path``. Failures
    are returned with their reason, never raised."""
    if controller_path is not None:
        return _given_controller(controller_path, env_id, env_kwargs)
    job = SynthesisJob(env_id, Path(out_dir), timeout_s=timeout_s, env_kwargs=env_kwargs,
                       use_cache=use_cache)  # fmt: skip
    return job.start().wait()


def _given_controller(
    path: str | Path, env_id: str, env_kwargs: dict[str, Any] | None
) -> Certified:
    try:
        pol = load_certified(path, env_id, env_kwargs)
    except Exception as err:  # noqa: BLE001 - reported in the table
        return Certified(None, f"cannot load {path}: {err}")
    return Certified(pol, None, None, cached=True, path=Path(path))


def _read_json(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}


# --- evaluation with caching -------------------------------------------------------------------


def _cached_eval(
    cache: Path,
    key: dict[str, Any],
    policy_factory: Any,
    env_id: str,
    *,
    episodes: int,
    seed: int,
    k_cycles: int,
    env_kwargs: dict[str, Any] | None,
    record_positions: int,
    use_cache: bool,
) -> tuple[dict[str, Any], list[list[list[float]]]]:
    """The harness summary and recorded trajectories, from ``cache`` when the key matches."""
    key = {**key, "env_code": code_digest("abocd_gym"), "harness": _harness_digest(),
           "episodes": episodes, "seed": seed, "k_cycles": k_cycles,
           "env_kwargs": env_kwargs or {}, "record_positions": record_positions}  # fmt: skip
    h = config_hash(key)
    if use_cache and cache.exists():
        saved = json.loads(cache.read_text())
        if saved.get("hash") == h:
            return saved["summary"], saved["trajectories"]
    m: EvalMetrics = evaluate(
        policy_factory(),
        env_id,
        episodes=episodes,
        seed=seed,
        k_cycles=k_cycles,
        env_kwargs=env_kwargs,
        record_positions=record_positions,
    )
    trajs = [r.positions for r in m.records if r.positions]
    cache.parent.mkdir(parents=True, exist_ok=True)
    cache.write_text(json.dumps({"hash": h, "summary": m.summary(), "trajectories": trajs}))
    return m.summary(), trajs


def _harness_digest() -> str:
    """The evaluation code's digest (``harness.py``, ``ppo.py``): evaluations are recomputed
    when it changes, not when the plots or the table do."""
    import hashlib

    from baselines import harness, ppo

    h = hashlib.sha256()
    for mod in (harness, ppo):
        h.update(Path(mod.__file__).read_bytes())
    return h.hexdigest()[:16]


def _metrics_like(summary: dict[str, Any]) -> EvalMetrics:
    fields = {k: summary[k] for k in EvalMetrics.__dataclass_fields__
              if k != "records" and k in summary}  # fmt: skip
    fields["satisfaction_ci95"] = tuple(fields["satisfaction_ci95"])
    return EvalMetrics(**fields, records=[])


# --- the comparison ----------------------------------------------------------------------------


OBSERVATION = {
    "certified": "colour (the controller's memory)",
    "mlp": "colour",
    "framestack": "last colours (frame stack)",
    "lstm": "colour (LSTM memory)",
    "privileged": "colour + automaton state (PRIVILEGED)",
    "random": "none",
}


def _train_job(job: dict[str, Any], queue: Any = None) -> dict[str, Any]:
    """One training run (in a worker process when ``queue`` reports progress)."""
    hook = None
    if queue is not None:
        key = job["key"]

        def hook(n: int) -> None:
            queue.put((key, n))

    tr = train_ppo(
        job["env_id"],
        job["policy"],
        job["timesteps"],
        job["seed"],
        job["out_dir"],
        env_kwargs=job["env_kwargs"],
        progress=job["progress"] and queue is None,
        k_cycles=job["k_cycles"],
        use_cache=job["use_cache"],
        progress_hook=hook,
    )
    return {"key": job["key"], "out_dir": str(tr.out_dir), "config": tr.config,
            "summary": tr.summary, "cached": tr.cached}  # fmt: skip


def _eval_job(job: dict[str, Any]) -> dict[str, Any]:
    """One evaluation (any policy kind), cached under ``job['cache']``."""
    kind = job["kind"]
    env_id, env_kwargs = job["env_id"], job["env_kwargs"]

    def factory() -> Any:
        if kind == "certified":
            return load_certified(job["path"], env_id, env_kwargs)
        if kind == "learned":
            # trained by this program into its own output directory: trusted
            return load_learned(job["path"], trust=True)
        import gymnasium as gym

        import abocd_gym  # noqa: F401

        env = gym.make(env_id, **(env_kwargs or {}))
        space = env.action_space
        env.close()
        return RandomPolicy(space, seed=0)

    summary, trajs = _cached_eval(
        Path(job["cache"]),
        job["key"],
        factory,
        env_id,
        episodes=job["episodes"],
        seed=job["seed"],
        k_cycles=job["k_cycles"],
        env_kwargs=env_kwargs,
        record_positions=job["record_positions"],
        use_cache=job["use_cache"],
    )
    return {"name": job["name"], "summary": summary, "trajectories": trajs}


def _run_jobs(
    fn: Any,
    jobs: list[dict[str, Any]],
    workers: int,
    console: Any,
    label: str,
    totals: dict[str, int] | None = None,
) -> list[dict[str, Any]]:
    """Run ``fn`` over ``jobs`` (in order of the result list), in ``workers`` processes when
    more than one; a rich progress bar follows the workers' reports."""
    if not jobs:
        return []
    if workers <= 1 or len(jobs) == 1:
        return [fn(j) for j in jobs]
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, wait
    from queue import Empty

    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    ctx = mp.get_context("spawn")
    with ctx.Manager() as manager:
        queue = manager.Queue() if totals else None
        with (
            ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool,
            Progress("[progress.description]{task.description}", BarColumn(),
                     MofNCompleteColumn(), TimeElapsedColumn(), console=console,
                     transient=False) as bar,  # fmt: skip
        ):
            futures = [pool.submit(fn, j, queue) if totals else pool.submit(fn, j) for j in jobs]
            overall = bar.add_task(f"{label} ({workers} processes)", total=len(jobs))
            tasks: dict[str, Any] = {}
            if totals:
                for key, total in totals.items():
                    tasks[key] = bar.add_task(f"  {key}", total=total)
            pending = set(futures)
            while pending:
                done, pending = wait(pending, timeout=0.5)
                bar.update(overall, completed=len(futures) - len(pending))
                while queue is not None:
                    try:
                        key, n = queue.get_nowait()
                    except (Empty, OSError, EOFError):
                        break
                    if key in tasks:
                        bar.update(tasks[key], completed=n)
            results = [f.result() for f in futures]
            for r in results:
                if totals and r.get("key") in tasks:
                    bar.update(tasks[r["key"]], completed=totals[r["key"]])
    return results


def default_workers() -> int:
    """Worker processes for training and evaluation: one per CPU core, at most 4."""
    return max(1, min(cpu_count(), 4))


def run_compare(
    env_id: str,
    out_dir: str | Path,
    budget: Budget,
    *,
    eval_seed: int = 10_000,
    k_cycles: int = DEFAULT_K_CYCLES,
    env_kwargs: dict[str, Any] | None = None,
    certified: bool = True,
    controller_path: str | Path | None = None,
    use_cache: bool = True,
    progress: bool = True,
    plots: bool = True,
    workers: int | None = None,
    console: Any = None,
) -> dict[str, Any]:
    """Run the whole comparison; returns the ``compare.json`` dictionary (also written).

    Synthesis runs in a background subprocess while the PPO variants train in ``workers``
    processes (default: one per core); then every policy is evaluated on the same seeded
    episodes (``reset(seed=eval_seed + i)``).
    """
    from rich.console import Console

    import abocd_gym  # noqa: F401  (fail early on an unknown environment id)

    if console is None:
        console = Console()
        if not console.is_terminal:
            console = Console(width=120)
    workers = default_workers() if workers is None else max(1, workers)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    _check_env(env_id, env_kwargs)
    ev = {"env_id": env_id, "env_kwargs": env_kwargs, "episodes": budget.episodes,
          "seed": eval_seed, "k_cycles": k_cycles, "use_cache": use_cache}  # fmt: skip

    # 1. the certified controller: synthesis starts in the background
    job: SynthesisJob | None = None
    cert: Certified | None = None
    if certified and controller_path is not None:
        cert = _given_controller(controller_path, env_id, env_kwargs)
    elif certified:
        console.print(f"[bold]certified controller[/bold]: synthesizing for {env_id} in the "
                      f"background (limit {budget.synthesis_timeout_s:.0f} s)")  # fmt: skip
        job = SynthesisJob(env_id, out / "certified", timeout_s=budget.synthesis_timeout_s,
                           env_kwargs=env_kwargs, use_cache=use_cache).start()  # fmt: skip
        if job.cached is not None:
            console.print("  (cached)")

    # 2. the learned policies: train (or reuse) every variant and seed
    train_jobs = [
        {"key": f"ppo-{v}-seed{seed}", "env_id": env_id, "policy": v,
         "timesteps": budget.timesteps, "seed": seed,
         "out_dir": str(out / "ppo" / v / f"seed{seed}"), "env_kwargs": env_kwargs,
         "progress": progress, "k_cycles": k_cycles, "use_cache": use_cache}
        for v in budget.policies
        for seed in budget.seeds
    ]  # fmt: skip
    t_train = time.perf_counter()
    # the synthesis subprocess shares the cores with the training processes meanwhile
    n_workers = workers
    if train_jobs:
        console.print(f"[bold]training[/bold] {len(train_jobs)} PPO runs "
                      f"({budget.timesteps:,} steps each) ...")  # fmt: skip
    # cache hits are read here; only the runs still to train go to the worker processes
    trained: dict[str, dict[str, Any]] = {}
    todo = []
    for j in train_jobs:
        cfg = training_config(env_id, j["policy"], j["timesteps"], j["seed"], env_kwargs,
                              k_cycles=k_cycles)  # fmt: skip
        hit = cached_run(j["out_dir"], cfg) if use_cache else None
        if hit is None:
            todo.append(j)
        else:
            trained[j["key"]] = {"key": j["key"], "out_dir": str(hit.out_dir),
                                 "config": hit.config, "summary": hit.summary, "cached": True}
    totals = {j["key"]: j["timesteps"] for j in todo} if progress else None
    for r in _run_jobs(_train_job, todo, n_workers, console, "training", totals):
        trained[r["key"]] = r
    train_wall = time.perf_counter() - t_train
    for j in train_jobs:
        r = trained[j["key"]]
        sm = r["summary"]
        console.print(f"  {j['key']}: {sm['timesteps']:,} steps in {sm['wall_time_s']:.1f} s"
                      + (" (cached)" if r["cached"] else "")
                      + f", {sm['violating_episodes']} of {sm['episodes']} training episodes "
                      "violated the task")  # fmt: skip

    # 3. wait for the synthesis
    if job is not None:
        cert = job.wait()
    if cert is not None:
        if cert.policy is None:
            console.print(f"  certified controller not available: {cert.reason}")
        else:
            console.print(f"  certified controller ready ({_fmt(cert.wall_time_s, digits=1)} s"
                          + (", cached" if cert.cached else "") + ")")  # fmt: skip

    # 4. evaluate everything on the same seeded episodes
    eval_jobs: list[dict[str, Any]] = []
    if cert is not None and cert.policy is not None:
        digest = _file_digest(cert.path) if cert.path else "given"
        eval_jobs.append({"name": "certified", "kind": "certified", "path": str(cert.path),
                          "cache": str(out / "eval" / "certified.json"),
                          "key": {"policy": "certified", "controller": digest},
                          "record_positions": 3, **ev})  # fmt: skip
    for j in train_jobs:
        r = trained[j["key"]]
        first = j["seed"] == budget.seeds[0]
        eval_jobs.append({"name": j["key"], "kind": "learned", "path": r["out_dir"],
                          "cache": str(out / "eval" / f"{j['key']}.json"),
                          "key": {"policy": j["key"], "train_hash": r["config"]["hash"]},
                          "record_positions": 3 if first else 0, **ev})  # fmt: skip
    eval_jobs.append({"name": "random", "kind": "random", "path": None,
                      "cache": str(out / "eval" / "random.json"), "key": {"policy": "random"},
                      "record_positions": 3, **ev})  # fmt: skip
    console.print(f"[bold]evaluating[/bold] {len(eval_jobs)} policies x {budget.episodes} "
                  f"episodes (seeds {eval_seed}..{eval_seed + budget.episodes - 1}) ...")
    # worker processes pay off only for long evaluations (each starts in seconds)
    eval_workers = workers if budget.episodes * len(eval_jobs) >= 60 else 1
    evals = {r["name"]: r for r in _run_jobs(_eval_job, eval_jobs, eval_workers, console,
                                             "evaluation")}  # fmt: skip

    # 5. the rows
    rows: dict[str, dict[str, Any]] = {}
    trajectories: dict[str, list[list[list[float]]]] = {}
    if cert is not None:
        row = _row("certified", "certified", False)
        row["synthesis"] = {"wall_time_s": cert.wall_time_s, "cached": cert.cached,
                            "report": cert.report,
                            "controller_file": str(cert.path) if cert.path else None}  # fmt: skip
        if cert.policy is None:
            row["reason"] = cert.reason
        else:
            _fill(row, [evals["certified"]["summary"]])
            trajectories["certified"] = evals["certified"]["trajectories"]
        rows["certified"] = row
    for variant in budget.policies:
        name = f"ppo-{variant}"
        row = _row(name, "learned", variant in PRIVILEGED, OBSERVATION[variant])
        keys = [f"{name}-seed{seed}" for seed in budget.seeds]
        _fill(row, [evals[k]["summary"] for k in keys])
        trajectories[name] = evals[keys[0]]["trajectories"]
        summaries = [trained[k]["summary"] for k in keys]
        row["training"] = {
            "timesteps": int(sum(t["timesteps"] for t in summaries)),
            "timesteps_per_seed": budget.timesteps,
            "wall_time_s": float(sum(t["wall_time_s"] for t in summaries)),
            "episodes": int(sum(t["episodes"] for t in summaries)),
            "violation_steps": int(sum(t["violation_steps"] for t in summaries)),
            "violating_episodes": int(sum(t["violating_episodes"] for t in summaries)),
            "seeds": list(budget.seeds),
            "per_seed": summaries,
            "logs": [str(Path(trained[k]["out_dir"]) / "training_log.csv") for k in keys],
        }
        rows[name] = row
    row = _row("random", "random", False, OBSERVATION["random"])
    _fill(row, [evals["random"]["summary"]])
    trajectories["random"] = evals["random"]["trajectories"]
    rows["random"] = row

    result: dict[str, Any] = {
        "schema": SCHEMA,
        "env_id": env_id,
        "budget": budget.name,
        "settings": {
            "timesteps": budget.timesteps,
            "seeds": list(budget.seeds),
            "episodes": budget.episodes,
            "eval_seed": eval_seed,
            "k_cycles": k_cycles,
            "policies": list(budget.policies),
            "synthesis_timeout_s": budget.synthesis_timeout_s,
            "env_kwargs": env_kwargs or {},
            "workers": workers,
        },
        "policies": rows,
        "plots": {},
        "wall_time_s": None,
        "training_wall_time_s": round(train_wall, 3),
        "versions": _versions(),
    }
    if plots:
        from baselines import plots as plotting

        result["plots"] = plotting.write_all(result, trajectories, out, env_id, env_kwargs)
    result["wall_time_s"] = round(time.perf_counter() - t_start, 3)
    (out / "compare.json").write_text(json.dumps(result, indent=2, default=_json_default) + "\n")
    console.print(render_table(result))
    for line in unavailable_notes(result):
        console.print(line)
    console.print(f"wrote {out / 'compare.json'}"
                  + (f" and {len(result['plots'])} plots" if result["plots"] else "")
                  + f" in {result['wall_time_s']:.0f} s")  # fmt: skip
    return result


def _check_env(env_id: str, env_kwargs: dict[str, Any] | None) -> None:
    import gymnasium as gym

    try:
        gym.make(env_id, **(env_kwargs or {})).close()
    except gym.error.Error as err:
        known = sorted(k for k in gym.registry if k.startswith("ABoCD"))
        raise ValueError(f"unknown environment {env_id!r} ({err}); known: {known}") from None
    except TypeError as err:
        raise ValueError(f"bad --env-kwargs for {env_id}: {err}") from None


def _versions() -> dict[str, str]:
    import gymnasium
    import sb3_contrib
    import stable_baselines3

    return {"python": platform.python_version(), "gymnasium": gymnasium.__version__,
            "stable_baselines3": stable_baselines3.__version__,
            "sb3_contrib": sb3_contrib.__version__}  # fmt: skip


def _json_default(o: Any) -> Any:
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    return str(o)


def _file_digest(path: Path) -> str:
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def _row(name: str, kind: str, privileged: bool, observation: str | None = None) -> dict[str, Any]:
    return {
        "kind": kind,
        "privileged": privileged,
        "observation": observation or OBSERVATION.get(name, ""),
        "available": False,
        "reason": None,
        "metrics": {},
        "ci95": {},
        "violations": None,
        "episodes": 0,
        "per_seed": [],
    }


def _fill(row: dict[str, Any], summaries: Sequence[dict[str, Any]]) -> None:
    agg = aggregate([_metrics_like(s) for s in summaries])
    row.update(
        available=True,
        metrics=agg["mean"],
        ci95=agg["ci95"],
        violations=agg["violations"],
        episodes=agg["episodes"],
        per_seed=list(summaries),
    )
    if len(summaries) == 1:
        row["satisfaction_ci95_episodes"] = summaries[0]["satisfaction_ci95"]


# --- the table ---------------------------------------------------------------------------------


def _fmt(value: float | None, ci: float | None = None, pct: bool = False, digits: int = 2) -> str:
    """``value`` (± the CI half-width); a rate's interval is shown clipped to [0, 100] %."""
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return "-"
    if pct:
        s = f"{100 * value:.0f}%"
        if ci is not None:
            lo, hi = max(0.0, value - ci), min(1.0, value + ci)
            s += f" [{100 * lo:.0f}-{100 * hi:.0f}]"
        return s
    s = f"{value:.{digits}f}"
    if ci is not None:
        s += f" ± {ci:.{digits}f}"
    return s


def table_rows(result: dict[str, Any], full_reason: bool = True) -> list[list[str]]:
    """The comparison table as strings (one list per policy), for the console and Markdown."""
    out = []
    for name, row in result["policies"].items():
        label = name + (" (privileged)" if row.get("privileged") else "")
        if row["kind"] == "certified":
            syn = row.get("synthesis", {})
            steps, wall = "0 (synthesis)", _fmt(syn.get("wall_time_s"), digits=1) + " s"
        elif row["kind"] == "learned":
            tr = row["training"]
            steps = f"{tr['timesteps_per_seed']:,} x {len(tr['seeds'])}"
            wall = _fmt(tr["wall_time_s"], digits=1) + " s"
        else:
            steps, wall = "0", "-"
        if not row["available"]:
            reason = row["reason"] if full_reason else "see below"
            out.append([label, f"not available: {reason}", "", "", "", "", steps, wall])
            continue
        m, c = row["metrics"], row["ci95"]
        out.append([
            label,
            _fmt(m["satisfaction_rate"], c.get("satisfaction_rate"), pct=True),
            _fmt(m["violation_rate"], c.get("violation_rate"), pct=True),
            _fmt(m["violation_step_rate"], None, digits=4),
            str(row["violations"]),
            _fmt(m["mean_cycles"], c.get("mean_cycles")),
            steps,
            wall,
        ])  # fmt: skip
    return out


TABLE_HEADER = ["policy", "satisfied", "violating ep.", "viol./step", "violations",
                "cycles/ep", "training steps", "train/synth time"]  # fmt: skip
"""Columns: satisfaction rate, share of episodes with a violation, violating steps per step,
violating steps over all evaluation episodes, mean accepting visits per episode, training
timesteps (per seed x seeds), wall time of training (all seeds) or of synthesis."""


def render_table(result: dict[str, Any]) -> Any:
    """A rich table of the comparison."""
    from rich.table import Table

    s = result["settings"]
    t = Table(
        title=f"{result['env_id']}: {s['episodes']} evaluation episodes (seed {s['eval_seed']}), "
        f"satisfied = no violation and >= {s['k_cycles']} cycles; ± = 95% CI over "
        f"{len(s['seeds'])} training seeds"
    )
    for h in TABLE_HEADER:
        t.add_column(h, justify="left" if h == "policy" else "right", no_wrap=h == "policy")
    for r in table_rows(result, full_reason=False):
        t.add_row(*r)
    return t


def unavailable_notes(result: dict[str, Any]) -> list[str]:
    """One line per policy that is not available, with the reason."""
    return [f"{name}: not available: {row['reason']}"
            for name, row in result["policies"].items() if not row["available"]]  # fmt: skip


def markdown_table(result: dict[str, Any]) -> str:
    """The comparison table in Markdown (for the README)."""
    lines = ["| " + " | ".join(TABLE_HEADER) + " |", "|" + "---|" * len(TABLE_HEADER)]
    for r in table_rows(result):
        lines.append("| " + " | ".join(c.replace("|", "/") for c in r) + " |")
    return "\n".join(lines)


def cpu_count() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


__all__ = [
    "BUDGETS",
    "COMPARE_KEYS",
    "METRIC_NAMES",
    "POLICY_KEYS",
    "Budget",
    "get_budget",
    "markdown_table",
    "render_table",
    "run_compare",
    "synthesize_certified",
    "load_certified",
    "read_training_log",
]
