"""The comparison's job runner: in process, in worker processes, and the optional Ray path."""

from __future__ import annotations

import pytest
from rich.console import Console

from baselines.evaluation.parallel import run_jobs


def _square(job: dict) -> dict:
    return {"key": job["key"], "value": job["x"] ** 2}


def test_jobs_keep_their_order_in_process_and_in_workers() -> None:
    jobs = [{"key": f"j{i}", "x": i} for i in range(4)]
    console = Console(quiet=True)
    serial = run_jobs(_square, jobs, 1, console, "serial")
    parallel = run_jobs(_square, jobs, 2, console, "parallel")
    assert [r["value"] for r in serial] == [0, 1, 4, 9]
    assert parallel == serial


def test_ray_is_optional_and_asked_for_by_name(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "ray", None)  # as if the [ray] extra were missing
    with pytest.raises(ValueError, match=r"abocd\[ray\]"):
        run_jobs(_square, [{"key": "a", "x": 1}], 1, Console(quiet=True), "ray", ray="local")


def test_ray_results_come_back_in_job_order(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:  # noqa: ANN001
    import sys

    from fake_ray import FakeRay

    fake = FakeRay(tmp_path)
    monkeypatch.setitem(sys.modules, "ray", fake)
    jobs = [{"key": f"j{i}", "x": i} for i in range(4)]
    out = run_jobs(_square, jobs, 1, Console(quiet=True), "ray", ray="local")
    assert [r["value"] for r in out] == [0, 1, 4, 9]  # the stand-in finishes them in reverse
    assert fake.inits == [{"log_to_driver": False}]  # local: no working_dir shipped
