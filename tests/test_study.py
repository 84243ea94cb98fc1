"""The resumable study (``baselines.evaluation.study``, ``scripts/bench_compare.py``): records,
resume, refusal, the table, the marked block of the documentation."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import pytest
from fake_ray import FakeRay

from baselines.evaluation.budgets import get_budget
from baselines.evaluation.study import (
    RECORD_SCHEMA,
    RecordError,
    Run,
    StudySettings,
    parse_shard,
    plan_runs,
    read_record,
    record_status,
    remove_temporaries,
    run_digest,
    run_study,
    shard,
    write_atomic,
)
from baselines.evaluation.study.campaign import Campaign, run_campaign
from baselines.evaluation.study.docs import BEGIN, END, update_doc
from baselines.evaluation.study.plots import seed_plot
from baselines.evaluation.study.result import study_result, throughput
from baselines.evaluation.study.table import study_markdown, write_study_outputs

ROOT = Path(__file__).resolve().parents[1]

ENV = "ABoCD-PointTiles-v0"  # synthesizes in seconds


def _budget(seeds: tuple[int, ...] = (0,)):  # noqa: ANN202
    return get_budget(
        "smoke", timesteps=256, seeds=seeds, episodes=3, policies=("mlp",), synthesis_timeout_s=30.0
    )


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, dict[str, int]]:
    root = tmp_path_factory.mktemp("study")
    scratch = tmp_path_factory.mktemp("scratch")
    counts = run_study(ENV, _budget(), root, scratch=scratch, workers=1, log=io.StringIO())
    return root, scratch, counts


def test_every_run_writes_a_record(study: tuple[Path, Path, dict[str, int]]) -> None:
    root, _, counts = study
    assert counts == {"planned": 3, "skipped": 0, "done": 3, "failed": 0}
    names = sorted(p.name for p in (root / ENV).glob("*.json"))
    assert names == [
        "certified-controller.json",
        "certified.json",
        "ppo-mlp-seed0.json",
        "random.json",
    ]
    rec = read_record(root / ENV / "ppo-mlp-seed0.json")
    assert rec["schema"] == RECORD_SCHEMA and rec["seed"] == 0 and rec["variant"] == "mlp"
    assert rec["hyper"]["n_epochs"] == 10
    assert rec["training"]["timesteps"] >= 256 and rec["training"]["steps_per_s"] > 0
    assert set(rec["eval"]) == {"deterministic", "stochastic"}
    assert rec["eval"]["deterministic"]["episodes"] == 3
    assert len(rec["load_avg"]["start"]) == 3 and rec["machine"]["cpus"] >= 1
    assert rec["curve"]["timesteps"] == sorted(rec["curve"]["timesteps"])
    assert "model.zip" not in json.dumps(rec)  # no weights, no paths to them
    cert = read_record(root / ENV / "certified.json")
    assert cert["eval"]["deterministic"]["violations"] == 0


def test_resume_skips_finished_runs(study: tuple[Path, Path, dict[str, int]]) -> None:
    root, scratch, _ = study
    path = root / ENV / "ppo-mlp-seed0.json"
    before = path.stat().st_mtime_ns
    counts = run_study(ENV, _budget(), root, scratch=scratch, workers=1, log=io.StringIO())
    assert counts == {"planned": 3, "skipped": 3, "done": 0, "failed": 0}
    assert path.stat().st_mtime_ns == before


def test_corrupt_record_is_refused_and_rerun(study: tuple[Path, Path, dict[str, int]]) -> None:
    root, scratch, _ = study
    path = root / ENV / "ppo-mlp-seed0.json"
    good = path.read_text()
    path.write_text(good[: len(good) // 2])  # a half-written record
    with pytest.raises(RecordError, match="ppo-mlp-seed0.json: not valid JSON"):
        read_record(path)
    log = io.StringIO()
    counts = run_study(ENV, _budget(), root, scratch=scratch, workers=1, log=log)
    assert counts["done"] == 1 and counts["skipped"] == 2
    assert "refusing" in log.getvalue() and "ppo-mlp-seed0.json" in log.getvalue()
    assert read_record(path)["digest"] == json.loads(good)["digest"]


def test_record_of_other_settings_is_stale(study: tuple[Path, Path, dict[str, int]]) -> None:
    root, _, _ = study
    run = Run(ENV, "learned", "mlp", 0)
    s = StudySettings(_budget())
    assert record_status(run, root, run_digest(run, s))[0] == "done"
    other = StudySettings(
        get_budget(
            "smoke",
            timesteps=300,
            seeds=(0,),
            episodes=3,
            policies=("mlp",),
            synthesis_timeout_s=30.0,
        )
    )
    status, msg = record_status(run, root, run_digest(run, other))
    assert status == "stale" and "rerun" in msg


def test_missing_keys_and_wrong_schema_are_refused(tmp_path: Path) -> None:
    p = tmp_path / "x.json"
    p.write_text(json.dumps({"schema": "something/else"}))
    with pytest.raises(RecordError, match="not a study record"):
        read_record(p)
    p.write_text(json.dumps({"schema": RECORD_SCHEMA, "env_id": ENV}))
    with pytest.raises(RecordError, match="missing"):
        read_record(p)


def test_table_marks_incomplete_rows(study: tuple[Path, Path, dict[str, int]]) -> None:
    root, _, _ = study
    planned = _budget(seeds=(0, 1))  # seed 1 never ran
    res = study_result(ENV, planned, root)
    assert res.runs_planned == 4 and res.runs_done == 3
    row = res.policies["ppo-mlp"]
    assert (row.seeds_done, row.seeds_planned) == (1, 2)
    md = study_markdown(ENV, planned, root)
    assert "**3 of 4 planned runs complete**" in md
    line = next(x for x in md.splitlines() if x.startswith("| ppo-mlp"))
    assert "incomplete: 1 of 2" in line and "| 1 of 2 |" in line
    cert = next(x for x in md.splitlines() if x.startswith("| certified"))
    assert "incomplete" not in cert and "| 1 of 1 |" in cert
    assert (throughput(res).planned_total_s or 0) > 0


def test_table_says_not_run_yet(tmp_path: Path) -> None:
    md = study_markdown(ENV, _budget(), tmp_path)
    assert "**0 of 3 planned runs complete**" in md
    assert "not run yet" in md
    res = study_result(ENV, _budget(), tmp_path)
    assert not seed_plot(res, tmp_path / "p.png") and not (tmp_path / "p.png").exists()
    assert write_study_outputs(ENV, _budget(), tmp_path) == md  # no folder: nothing written
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_and_leftover_temporaries(tmp_path: Path) -> None:
    path = tmp_path / ENV / "r.json"
    write_atomic(path, {"a": 1})
    assert json.loads(path.read_text()) == {"a": 1}
    assert list(path.parent.glob(".*.tmp")) == []
    junk = path.parent / ".r.json.123.tmp"
    junk.write_text("{")
    assert remove_temporaries(tmp_path) == [junk] and not junk.exists()


def test_shards_partition_the_plan() -> None:
    plan = plan_runs(ENV, get_budget("full"))
    # certified, random, 13 variants x 5 seeds, random inside the shield
    assert len(plan) == 2 + 13 * 5 + 1
    assert plan[-1].row == "shielded-random" and plan[-1].seed is None
    parts = [shard(plan, i, 3) for i in range(3)]
    assert sorted(r.name for p in parts for r in p) == sorted(r.name for r in plan)
    # seed-major: every row gets its first seed before any row gets its second
    assert [r.seed for r in plan[2:15]] == [0] * 13
    assert {r.variant for r in plan[2:15]} >= {"fullstate", "fullstate+shaping", "belief"}
    assert parse_shard("1/3") == (1, 3) and parse_shard(None) == (0, 1)
    for bad in ("3/3", "x", "1/0"):
        with pytest.raises(ValueError, match="shard"):
            parse_shard(bad)


def test_campaign_rebuilds_the_table_only(study: tuple[Path, Path, dict[str, int]]) -> None:
    root, scratch, _ = study
    campaign = Campaign(envs=(ENV,), budget=_budget(seeds=(0, 1)), root=root, table_only=True)
    outcome = run_campaign(campaign, log=io.StringIO())
    assert "**3 of 4 planned runs complete**" in outcome.table and outcome.failed == 0
    assert (root / ENV / "table.md").read_text().count("incomplete: 1 of 2") == 1
    assert (root / ENV / "training_cost.png").stat().st_size > 0
    assert (root / ENV / "per_seed.png").stat().st_size > 0
    assert (root / ENV / "learning_curves.png").stat().st_size > 0
    with pytest.raises(ValueError, match="shard"):
        run_campaign(Campaign((ENV,), _budget(), root, scratch, shard_spec="2/2"))


def test_script_rebuilds_the_table_only(study: tuple[Path, Path, dict[str, int]]) -> None:
    """``scripts/bench_compare.py`` parses, runs the campaign and prints its table."""
    root, _, _ = study
    args = ["--table-only", "--resume", str(root), "--envs", ENV, "--budget", "smoke"]
    args += ["--timesteps", "256", "--seeds", "0,1", "--episodes", "3", "--policies", "mlp"]
    args += ["--synthesis-timeout", "30"]
    script = str(ROOT / "scripts" / "bench_compare.py")
    done = subprocess.run([sys.executable, script, *args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "**3 of 4 planned runs complete**" in done.stdout
    bad = subprocess.run([sys.executable, script, *args, "--shard", "2/2"], capture_output=True)
    assert bad.returncode == 2  # a bad shard is a usage error


def test_update_doc_replaces_only_the_marked_block(tmp_path: Path) -> None:
    doc = tmp_path / "comparison.md"
    doc.write_text(f"# head\n{BEGIN}\nold table\n{END}\ntail\n")
    update_doc(doc, "new table")
    assert doc.read_text() == f"# head\n{BEGIN}\nnew table\n{END}\ntail\n"
    plain = tmp_path / "README.md"
    plain.write_text("no markers here\n")
    with pytest.raises(ValueError, match="README.md lacks the markers"):
        update_doc(plain, "new table")
    assert plain.read_text() == "no markers here\n"


def test_ray_results_come_back_and_the_driver_writes_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import sys

    import baselines.evaluation.parallel as parallel

    node = tmp_path / "node"
    node.mkdir()
    fake = FakeRay(node)
    monkeypatch.setitem(sys.modules, "ray", fake)
    root, log = tmp_path / "study", io.StringIO()
    counts = run_study(
        ENV, _budget(), root, scratch=tmp_path / "driver-scratch", ray="ray://head:10001", log=log
    )
    assert counts == {"planned": 3, "skipped": 0, "done": 3, "failed": 0}
    init = fake.inits[0]
    assert init["address"] == "ray://head:10001"
    assert init["runtime_env"]["working_dir"] == str(parallel.PROJECT_ROOT) == str(ROOT)
    assert ".venv/" in init["runtime_env"]["excludes"]
    # the driver wrote every record and the controller copy; the "remote" tasks wrote none
    names = sorted(p.name for p in (root / ENV).glob("*.json"))
    assert names == [
        "certified-controller.json",
        "certified.json",
        "ppo-mlp-seed0.json",
        "random.json",
    ]
    assert not list(node.rglob("ppo-mlp-seed0.json")) and not list(node.rglob("certified.json"))
    assert (node / "runs" / "study" / ENV / "ppo" / "mlp" / "seed0").is_dir()  # node's scratch
    assert not (tmp_path / "driver-scratch").exists()
    cert = read_record(root / ENV / "certified.json")
    ctrl = (root / ENV / "certified-controller.json").read_bytes()
    assert cert["synthesis"]["controller_file"] == "certified-controller.json"
    import hashlib

    assert hashlib.sha256(ctrl).hexdigest() == cert["synthesis"]["controller_sha256"]
    lines = [ln for ln in log.getvalue().splitlines() if ln.startswith("[")]
    assert len(lines) == 3 and lines[-1].startswith("[3/3]")
    # a rerun finds them all
    again = run_study(
        ENV, _budget(), root, scratch=tmp_path / "s2", ray="ray://head:10001", log=io.StringIO()
    )
    assert again["skipped"] == 3 and again["done"] == 0
