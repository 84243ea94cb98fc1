"""The certified pipeline in a child process under a deadline and a memory cap, writing the
controller file and the report there (:func:`start_pipeline`, :class:`PipelineJob`).

The child is started with ``spawn`` by default: a fresh interpreter, whatever threads the
parent runs. The comparison starts its synthesis while PyTorch trains in other worker processes
and its own process may hold threads (a watcher, PyTorch's and BLAS's pools, a progress
monitor); a forked child would inherit any lock such a thread held at the fork, locked for
ever, and could hang in ``malloc``, a logging handler or a print. ``spawn`` costs about half a
second of imports and needs the problem, the options and the progress callback to pickle (a
:class:`~synthesis.problem.ControlProblem` is plain data; :func:`print_progress` is a function
of this package). A single-threaded caller (the command line) may pass ``start_method="fork"``:
the child then starts at once and writes to the same terminal.
"""

from __future__ import annotations

import dataclasses
import os
import threading
import time
from pathlib import Path
from typing import Any

from synthesis.limits import Limited, LimitedJob, default_max_memory, start_limited
from synthesis.pipeline.options import PipelineError, ProblemOrigin, SynthesisOptions
from synthesis.pipeline.records import PipelineOutcome, Progress, ProgressEvent
from synthesis.pipeline.run import run_pipeline, write_controller_file
from synthesis.problem import ControlProblem

# the child is killed this long after the run's deadline (its engine stops before it)
KILL_MARGIN_S = 0.25

PathLike = str | os.PathLike[str]


def check_target(option: str, target: PathLike | None) -> Path | None:
    """``target`` as a path a file can be written to (``None`` stays ``None``);
    :class:`PipelineError` for ``option`` when it is a directory or its folder is missing."""
    if target is None:
        return None
    path = Path(target)
    if path.is_dir():
        raise PipelineError(option, f"{path} is a directory; give a file name")
    if not path.parent.is_dir():
        raise PipelineError(option, f"the directory of {path} does not exist")
    return path


def run_and_write(
    problem: ControlProblem,
    options: SynthesisOptions,
    origin: ProblemOrigin | None = None,
    controller_path: PathLike | None = None,
    report_path: PathLike | None = None,
    progress: Progress | None = None,
) -> tuple[str, dict[str, Any]]:
    """:func:`run_pipeline`, then the controller file (when certified) and the report (JSON,
    atomically); ``(verdict, report)``. What a background job runs in its child."""
    from synthesis.controller.file_format import write_json_atomic

    t0 = time.perf_counter()
    result = run_pipeline(problem, options, origin=origin, progress=progress)
    if result.certified and controller_path is not None:
        result.report["seconds"] = round(time.perf_counter() - t0, 4)
        write_controller_file(controller_path, result, progress)
    result.report["seconds"] = round(time.perf_counter() - t0, 4)
    if report_path is not None:
        write_json_atomic(report_path, result.report)
        if progress is not None:
            progress(ProgressEvent("files", f"report written to {report_path}"))
    return result.verdict, result.report


class PipelineJob:
    """A background run of the pipeline (:func:`start_pipeline`): :meth:`poll` (``None`` while
    it runs), :meth:`wait`, :meth:`kill`; each returns the :class:`PipelineOutcome` once the
    run has ended. The deadline is enforced by these calls (see
    :class:`synthesis.limits.LimitedJob`); safe to share between threads."""

    def __init__(
        self,
        job: LimitedJob,
        options: SynthesisOptions,
        origin: ProblemOrigin,
        controller_path: Path | None,
        report_path: Path | None,
        log_path: Path | None,
    ) -> None:
        self._job, self.options, self.origin = job, options, origin
        self.controller_path, self.report_path, self.log_path = (
            controller_path,
            report_path,
            log_path,
        )
        self._outcome: PipelineOutcome | None = None
        self._lock = threading.Lock()  # one outcome, also when two threads see the end
        #: why the stop report could not be written (``None``: written, or none asked for)
        self.report_error: str | None = None

    @property
    def pid(self) -> int:
        return self._job.pid

    @property
    def stage(self) -> str | None:
        """The stage the child runs now (as :func:`synthesis.limits.set_stage` names it)."""
        return self._job.stage

    def poll(self) -> PipelineOutcome | None:
        lim = self._job.poll()
        return None if lim is None else self._finish(lim)

    def wait(self) -> PipelineOutcome:
        return self._finish(self._job.wait())

    def kill(self) -> PipelineOutcome:
        return self._finish(self._job.kill())

    def _finish(self, lim: Limited) -> PipelineOutcome:
        with self._lock:
            if self._outcome is None:
                self._outcome = self._conclude(lim)
            return self._outcome

    def _conclude(self, lim: Limited) -> PipelineOutcome:
        from synthesis.abstraction.errors import AbstractionTooLarge

        if lim.status == "ok":
            verdict, report = lim.value
            path = self.controller_path if verdict == "certified" else None
            outcome = PipelineOutcome(verdict, report, path, lim)
        elif lim.status == "error" and not isinstance(lim.error, AbstractionTooLarge):
            outcome = PipelineOutcome("error", {}, None, lim)
        else:
            verdict = "memory" if lim.status == "error" else lim.status
            outcome = PipelineOutcome(verdict, self._stop_report(verdict, lim), None, lim)
        self._log(outcome)
        return outcome

    def _stop_report(self, verdict: str, lim: Limited) -> dict[str, Any]:
        """The short report of a run that ended without a result; written to the report file."""
        from synthesis.controller.file_format import ControllerFileError, write_json_atomic

        report = {
            "env_id": self.origin.env_id,
            "realizable": None,
            "certified": False,
            "controller_file": None,
            "stopped": verdict,
            "stage": lim.stage or "start",
            "timeout": self.options.timeout_s,
            "max_memory": self.options.max_memory,
            "seconds": round(lim.seconds, 4),
            "peak_rss_mib": lim.peak_rss_mib,  # the resident peak (what max_memory caps)
        }
        if lim.detail:
            report["detail"] = lim.detail
        if self.report_path is not None:
            try:
                write_json_atomic(self.report_path, report)
            except (ControllerFileError, OSError) as exc:
                self.report_error = str(exc)
        return report

    def _log(self, outcome: PipelineOutcome) -> None:
        if self.log_path is None:
            return
        lim = outcome.limits
        line = f"pipeline: {outcome.verdict} (stage {lim.stage or 'start'}, {lim.seconds:.1f} s"
        if outcome.error is not None:
            line += f"; {type(outcome.error).__name__}: {outcome.error}"
        elif lim.detail:
            line += f"; {lim.detail}"
        with open(self.log_path, "a", encoding="utf-8") as fh:
            fh.write(line + ")\n")


def start_pipeline(
    problem: ControlProblem,
    options: SynthesisOptions | None = None,
    *,
    controller_path: PathLike | None = None,
    report_path: PathLike | None = None,
    origin: ProblemOrigin | None = None,
    progress: Progress | None = None,
    log_path: PathLike | None = None,
    start_method: str = "spawn",
) -> PipelineJob:
    """Start :func:`run_and_write` in a child process and return at once.

    The child's resident set is capped at ``options.max_memory`` (default:
    :func:`synthesis.limits.default_max_memory`, which also bounds the abstraction) and it is
    killed shortly after the run's deadline (``options.timeout_s`` counts from now). It writes
    the controller file (only when certified) and the report; after a stop (timeout, memory,
    the child died) the parent writes the short stop report. ``progress`` is called in the
    child; ``log_path``: the child's output goes to this file (appended), and the outcome is
    added as a last line. ``start_method``: the module docstring says why ``spawn``.

    Raises :class:`PipelineError` at once on bad options or targets (a directory, a missing
    folder).
    """
    options = options or SynthesisOptions()
    options.validate()
    out = check_target("controller_path", controller_path)
    rep = check_target("report_path", report_path)
    cap = options.max_memory if options.max_memory is not None else default_max_memory()
    deadline = options.end()
    options = dataclasses.replace(options, max_memory=cap, deadline=deadline)
    origin = origin or ProblemOrigin()
    limit = None if deadline is None else deadline - time.monotonic() + KILL_MARGIN_S
    job = start_limited(
        run_and_write,
        problem,
        options,
        origin,
        out,
        rep,
        progress,
        timeout=limit,
        max_memory=cap,
        start_method=start_method,
        log=log_path,
    )
    log = None if log_path is None else Path(log_path)
    return PipelineJob(job, options, origin, out, rep, log)


def run_limited_pipeline(
    problem: ControlProblem,
    options: SynthesisOptions | None = None,
    **kwargs: Any,
) -> PipelineOutcome:
    """:func:`start_pipeline` and wait for its outcome (the same keyword arguments)."""
    return start_pipeline(problem, options, **kwargs).wait()
