"""``scripts/bench_compare.py --ray`` on a real local Ray cluster (the ``[ray]`` extra; ``make
test`` installs it): a small shard of the study runs as Ray tasks, and its records equal those
of the same shard run without Ray."""

from __future__ import annotations

import importlib.util
import json
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from baselines.evaluation.study.records import load_records

ROOT = Path(__file__).resolve().parents[1]
ENV = "ABoCD-PointTiles-v0"
SHARD = ["--envs", ENV, "--timesteps", "1024", "--seeds", "0", "--episodes", "3"]
SHARD += ["--policies", "mlp"]
RUNS = ["certified", "ppo-mlp-seed0", "random"]
TIMED = {"wall_time_s", "steps_per_s"}
"""Keys of an evaluation or training summary that say how long, not what."""


@pytest.fixture
def ray_cluster() -> Iterator[Any]:
    """A local Ray instance of 2 CPUs, no dashboard, its files in a fresh temporary folder (a
    short path: Ray's socket names must stay under the Unix limit); shut down afterwards.
    Skips the test where Ray is not installed (imported here, not when the suite is collected)."""
    ray = pytest.importorskip("ray")
    temp = tempfile.mkdtemp(prefix="abocd-ray-")
    ray.init(num_cpus=2, include_dashboard=False, _temp_dir=temp, log_to_driver=False)
    try:
        yield ray
    finally:
        ray.shutdown()
        shutil.rmtree(temp, ignore_errors=True)


def _bench_compare() -> ModuleType:
    """``scripts/bench_compare.py`` as a module (scripts are not a package)."""
    path = ROOT / "scripts" / "bench_compare.py"
    spec = importlib.util.spec_from_file_location("bench_compare", path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _what(summary: dict[str, Any]) -> dict[str, Any]:
    """A summary without its timings."""
    return {k: v for k, v in summary.items() if k not in TIMED}


def _controller(study: Path) -> dict[str, Any]:
    """The certified controller copied next to the records, without its report and checksum."""
    doc = json.loads((study / ENV / "certified-controller.json").read_text())
    return {k: v for k, v in doc.items() if k not in ("report", "checksum")}


@pytest.mark.slow
def test_study_shard_on_a_local_ray_cluster_equals_the_plain_run(
    ray_cluster: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The records' digests are of the source code too: the two runs must see the same tree."""
    main = _bench_compare().main
    with_ray, plain = tmp_path / "ray", tmp_path / "plain"
    on_ray = [*SHARD, "--out", str(with_ray / "study"), "--scratch", str(with_ray / "scratch")]
    # "local" with Ray already started: the tasks go to this fixture's cluster
    assert main([*on_ray, "--ray", "local"]) == 0
    err = capsys.readouterr().err
    assert f"study: {len(RUNS)} Ray tasks on local" in err
    # every run was a task that finished in a Ray worker process (not in this driver)
    tasks = [e for e in ray_cluster.timeline() if e.get("cat") == "task::execute"]
    assert len(tasks) == len(RUNS)
    assert all(e["args"]["name"].endswith("study.execute.execute") for e in tasks)
    assert all(str(e["tid"]).startswith("worker:") for e in tasks)
    # the records came back to the driver, which wrote them; the workers used its scratch
    got, refused = load_records(with_ray / "study", ENV)
    assert sorted(got) == RUNS and not refused
    assert (with_ray / "scratch" / ENV / "ppo" / "mlp" / "seed0").is_dir()
    assert (with_ray / "study" / ENV / "certified-controller.json").is_file()

    argv = [*SHARD, "--out", str(plain / "study"), "--scratch", str(plain / "scratch")]
    assert main(argv) == 0
    want, refused = load_records(plain / "study", ENV)
    assert sorted(want) == RUNS and not refused
    for name in RUNS:
        a, b = got[name], want[name]
        assert a["digest"] == b["digest"] and a["digest_parts"] == b["digest_parts"], name
        assert a["available"] and b["available"], name
        assert set(a["eval"]) == set(b["eval"]), name
        for mode in a["eval"]:
            assert _what(a["eval"][mode]) == _what(b["eval"][mode]), (name, mode)
        assert a.get("trajectories") == b.get("trajectories"), name
        if "training" in b:
            assert _what(a["training"]) == _what(b["training"]), name
            assert a["curve"] == b["curve"], name
    # the same controller (its file's report holds timings and paths, so not the same bytes)
    ray_ctrl, plain_ctrl = (_controller(d / "study") for d in (with_ray, plain))
    assert ray_ctrl == plain_ctrl and ray_ctrl["mealy"]["n_states"] > 0
    trained = got["ppo-mlp-seed0"]["training"]
    assert trained["timesteps"] >= 1024 and not trained["cached"]  # trained in the worker
    # a rerun on Ray finds every record current and runs nothing
    assert main([*on_ray, "--ray", "local"]) == 0
    assert "3 already recorded, 0 to run" in capsys.readouterr().err
