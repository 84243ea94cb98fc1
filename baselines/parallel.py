"""Running the comparison's jobs: in this process, in worker processes, or on a Ray cluster.

Every job is a picklable dict and its function a module-level function, so the same jobs run
in ``concurrent.futures`` worker processes (``spawn``) on one machine or as Ray tasks on a
cluster (``ray`` is an optional extra, ``pip install abocd[ray]``, imported only when asked).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

Job = dict[str, Any]


def run_jobs(
    fn: Callable[..., dict[str, Any]],
    jobs: list[Job],
    workers: int,
    console: Any,
    label: str,
    totals: dict[str, int] | None = None,
    *,
    ray: str | None = None,
) -> list[dict[str, Any]]:
    """``[fn(job) for job in jobs]``, in ``workers`` processes when more than one, or as Ray
    tasks on the cluster at address ``ray`` (``"local"``: a Ray instance on this machine)."""
    if not jobs:
        return []
    if ray is not None:
        return ray_jobs(fn, jobs, ray, console, label)
    if workers <= 1 or len(jobs) == 1:
        return [fn(j) for j in jobs]
    return _process_jobs(fn, jobs, workers, console, label, totals)


def ray_jobs(
    fn: Callable[..., dict[str, Any]], jobs: list[Job], address: str, console: Any, label: str
) -> list[dict[str, Any]]:
    """The jobs as Ray tasks (one CPU each) on the cluster at ``address``, results in order."""
    try:
        import ray
    except ImportError:
        raise ValueError(
            "--ray needs Ray: pip install 'abocd[ray]' (an optional extra)"
        ) from None
    if not ray.is_initialized():
        ray.init(address=None if address == "local" else address, log_to_driver=False)
    task = ray.remote(num_cpus=1)(fn)
    refs = [task.remote(j) for j in jobs]
    console.print(f"{label}: {len(refs)} Ray tasks on {address}")
    return list(ray.get(refs))


def _process_jobs(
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

