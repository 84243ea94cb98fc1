"""The certified side of the comparison: synthesize (in the background, cached) or load a
controller.

:class:`SynthesisJob` runs the certified pipeline (:func:`synthesis.pipeline.start_pipeline`,
a child process of the library under a time and memory limit) for an environment's control
problem and caches the controller file and its report under the output directory, keyed by its
configuration; :func:`load_certified` refines a saved controller to the environment's robot
(Thm. 1).
"""

from __future__ import annotations

import json
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from baselines.common.digests import code_digest, config_hash

if TYPE_CHECKING:
    from synthesis.pipeline import PipelineJob, PipelineOutcome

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
    from synthesis.controller.load import load_refined_controller

    env = gym.make(env_id, **(env_kwargs or {}))
    try:
        return load_refined_controller(path, env, check_digest=check_digest)
    finally:
        env.close()


def _certified_config(env_id: str, env_kwargs: dict[str, Any] | None, timeout_s: float) -> dict:
    return {
        "env_id": env_id,
        "env_kwargs": env_kwargs or {},
        "timeout_s": timeout_s,
        "code": code_digest("synthesis", "abocd_gym"),
    }


def _failure_reason(outcome: PipelineOutcome) -> str:
    """Why the pipeline wrote no controller, from its verdict and report."""
    report, verdict, lim = outcome.report, outcome.verdict, outcome.limits
    if verdict == "unrealizable":
        why = (report.get("engine_report") or {}).get("reason")
        return "synthesis proved the task unrealizable on the abstraction" + (
            f" ({why})" if why else ""
        )
    if verdict == "not certified":
        return "the synthesized controller failed the certificate check"
    if verdict == "unknown":
        er = report.get("engine_report") or {}
        why = er.get("reason") or er.get("stop") or er.get("status") or "bound or timeout"
        enc = er.get("encoding") or []
        if enc and isinstance(enc[-1], dict) and "n" in enc[-1]:
            why += f" while trying {enc[-1]['n']} memory states"
        secs = report.get("seconds")
        return f"the synthesis engine gave up ({why}" + (f", {secs:.0f} s)" if secs else ")")
    stage = lim.stage or "start"
    if verdict == "memory":
        if outcome.error is not None:
            return f"synthesis failed: unknown: memory limit: {outcome.error}"
        why = f": {lim.detail}" if lim.detail else f" reached, resident peak {lim.peak_rss_mib} MiB"
        return f"synthesis failed: unknown: memory limit{why} (in {stage})"
    if verdict == "error":
        return f"synthesis failed: {type(outcome.error).__name__}: {str(outcome.error)[:200]}"
    return f"synthesis failed: the computation ended without an answer ({lim.detail}, in {stage})"


class SynthesisJob:
    """The certified pipeline for ``env_id`` in a child process with a hard wall-clock limit,
    started in the background so that PPO training can run meanwhile. Outcomes (a controller,
    a timeout, a proof of unrealizability) are cached in ``out_dir`` by configuration hash;
    crashes and bad input are not. The child's output goes to ``synthesize.log``."""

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
        self.log_file = self.out_dir / "synthesize.log"
        self.cfg = _certified_config(env_id, env_kwargs, timeout_s)
        self.hash = config_hash(self.cfg)
        self.use_cache = use_cache
        self.job: PipelineJob | None = None
        self.outcome: PipelineOutcome | None = None
        self.killed = False
        self.cached: Certified | None = None
        self._failed: str | None = None  # why the run could not even start
        self._t0 = 0.0
        self._finished: float | None = None

    def start(self) -> SynthesisJob:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        if self.use_cache and self.meta_file.exists():
            meta = read_json(self.meta_file)
            if meta.get("hash") == self.hash:
                self.cached = self._from_meta(meta)
                if self.cached is not None:
                    return self
        for stale in (self.file, self.report_file, self.meta_file):
            stale.unlink(missing_ok=True)
        self.log_file.write_text("")
        self._t0 = time.perf_counter()
        try:
            self.job = self._start_pipeline()
        except Exception as err:  # noqa: BLE001 - bad environment or options: the reason
            self._failed = f"synthesis failed: {type(err).__name__}: {err}"
            with open(self.log_file, "a", encoding="utf-8") as fh:
                fh.write(self._failed + "\n")
            self._finished = time.perf_counter()
            return self
        self._watcher = threading.Thread(target=self._watch, daemon=True)
        self._watcher.start()
        return self

    def _start_pipeline(self) -> PipelineJob:
        """The environment's control problem, synthesized as ``abocd synthesize ENV_ID
        --env-kwargs ... --timeout 0.9 T`` would (the same problem, report and controller
        file), in a child process of the library."""
        import gymnasium as gym

        import abocd_gym  # noqa: F401  (registers the environments)
        from abocd_gym.fingerprint import layout_sha256
        from synthesis.pipeline import (
            ProblemOrigin,
            SynthesisOptions,
            print_progress,
            start_pipeline,
        )

        origin = ProblemOrigin.of_environment(
            self.env_id, self.env_kwargs, hash_layout=layout_sha256
        )
        env = gym.make(self.env_id, **origin.make_kwargs())
        try:
            problem = env.unwrapped.control_problem
        finally:
            env.close()
        # the engine's own deadline comes first, so that the run still ends with a report
        options = SynthesisOptions(timeout_s=round(max(1.0, 0.9 * self.timeout_s), 1))
        return start_pipeline(
            problem,
            options,
            controller_path=self.file,
            report_path=self.report_file,
            origin=origin,
            progress=print_progress,
            log_path=self.log_file,
        )

    def _watch(self) -> None:
        """Record when the run ends (its wall time is the synthesis time); kill it at the
        limit."""
        assert self.job is not None
        timer = threading.Timer(self.timeout_s, self._kill)
        timer.daemon = True
        timer.start()
        try:
            self.outcome = self.job.wait()
        finally:
            timer.cancel()
        self._finished = time.perf_counter()

    def _kill(self) -> None:
        assert self.job is not None
        if self.job.poll() is None:
            self.killed = True
            self.job.kill()

    def _from_meta(self, meta: dict[str, Any]) -> Certified | None:
        report = read_json(self.report_file)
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
        wall = (self._finished or time.perf_counter()) - self._t0
        if self._failed is not None:
            return Certified(None, self._failed, wall, False, {})
        assert self.job is not None, "start() first"
        self._watcher.join()
        outcome = self.outcome
        assert outcome is not None
        wall = (self._finished or time.perf_counter()) - self._t0
        timed_out = self.killed or outcome.verdict == "timeout"
        report = read_json(self.report_file)
        reason: str | None = None
        if timed_out:
            reason = f"synthesis did not finish within {self.timeout_s:.0f} s"
        elif not outcome.certified or not self.file.exists():
            reason = _failure_reason(outcome)
        pol = None
        if reason is None:
            try:
                pol = load_certified(self.file, self.env_id, self.env_kwargs)
            except Exception as err:  # noqa: BLE001
                reason = f"cannot load {self.file}: {err}"
        meta = {
            "hash": self.hash,
            **self.cfg,
            "ok": reason is None,
            "reason": reason,
            "wall_time_s": wall,
            "verdict": outcome.verdict,
        }
        # a timeout or a finished synthesis is an outcome worth caching; a crash or bad input
        # is not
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
        return given_controller(controller_path, env_id, env_kwargs)
    job = SynthesisJob(
        env_id, Path(out_dir), timeout_s=timeout_s, env_kwargs=env_kwargs, use_cache=use_cache
    )
    return job.start().wait()


def given_controller(path: str | Path, env_id: str, env_kwargs: dict[str, Any] | None) -> Certified:
    try:
        pol = load_certified(path, env_id, env_kwargs)
    except Exception as err:  # noqa: BLE001 - reported in the table
        return Certified(None, f"cannot load {path}: {err}")
    return Certified(pol, None, None, cached=True, path=Path(path))


def read_json(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
