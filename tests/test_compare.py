"""``abocd compare`` / ``abocd evaluate``: the documented keys, the certified zero, caching."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from abocd.cli import main
from baselines.evaluation.budgets import get_budget
from baselines.evaluation.compare import (
    COMPARE_KEYS,
    POLICY_KEYS,
    CompareConfig,
    Comparison,
    run_compare,
)
from baselines.evaluation.metrics import METRIC_NAMES

SMALL = "ABoCD-PointTiles-v0"


@pytest.fixture(scope="module")
def small_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Comparison]:
    out = tmp_path_factory.mktemp("compare")
    # the point robot synthesizes in seconds; the limit keeps a failing synthesizer from
    # stalling the suite
    budget = get_budget(
        "smoke",
        timesteps=256,
        seeds=(0, 1),
        episodes=20,
        policies=("mlp",),
        synthesis_timeout_s=20.0,
    )
    result = run_compare(CompareConfig(SMALL, out, budget, progress=False, workers=1))
    return out, result


def test_compare_json_has_the_documented_keys(small_run: tuple[Path, Comparison]) -> None:
    out, result = small_run
    doc = json.loads((out / "compare.json").read_text())
    assert doc == json.loads(json.dumps(result.to_dict()))
    assert set(COMPARE_KEYS) <= set(doc)
    assert doc["schema"] == "abocd.compare/1"
    assert list(doc["policies"]) == ["certified", "ppo-mlp", "random"]
    for name, row in doc["policies"].items():
        assert set(POLICY_KEYS) <= set(row), name
        if row["available"]:
            assert set(METRIC_NAMES) <= set(row["metrics"]), name
    mlp = doc["policies"]["ppo-mlp"]
    assert mlp["training"]["seeds"] == [0, 1] and len(mlp["per_seed"]) == 2
    assert set(mlp["ci95"]) == set(METRIC_NAMES)
    # pooled Wilson interval over both seeds' episodes, the per-seed range, sampled actions
    lo, hi = mlp["pooled_ci95"]["satisfaction_rate"]
    assert 0 <= lo <= mlp["metrics"]["satisfaction_rate"] <= hi <= 1
    assert len(mlp["stochastic"]["per_seed"]) == 2 and mlp["stochastic"]["episodes"] == 40
    assert doc["settings"]["hyper"]["mlp"]["n_epochs"] == 10  # the sweep's setting
    assert "synthesis" in doc["policies"]["certified"]
    for plot in ("learning_curves", "training_violations", "trajectories"):
        assert (out / doc["plots"][plot]).stat().st_size > 0


def test_certified_controller_never_violates(small_run: tuple[Path, Comparison]) -> None:
    _, result = small_run
    cert = result.policies["certified"]
    assert cert.available, cert.reason
    assert cert.episodes == 20
    assert cert.violations == 0
    assert cert.metrics["violation_rate"] == 0.0
    assert all(s["aborted_episodes"] == 0 for s in cert.per_seed)


def test_evaluate_cli_certified(small_run: tuple[Path, Comparison], tmp_path: Path) -> None:
    out, result = small_run
    assert result.policies["certified"].available, result.policies["certified"].reason
    ctl = out / "certified" / "controller.json"
    js = tmp_path / "cert.json"
    assert (
        main(["evaluate", SMALL, "--controller", str(ctl), "--episodes", "5", "--json", str(js)])
        == 0
    )
    doc = json.loads(js.read_text())
    assert doc["violations"] == 0 and doc["aborted_episodes"] == 0


def test_rerun_is_cached(small_run: tuple[Path, Comparison]) -> None:
    out, first = small_run
    budget = get_budget(
        "smoke",
        timesteps=256,
        seeds=(0, 1),
        episodes=20,
        policies=("mlp",),
        synthesis_timeout_s=20.0,
    )
    again = run_compare(CompareConfig(SMALL, out, budget, progress=False, plots=False, workers=1))
    assert (again.policies["certified"].synthesis or {})["cached"]
    assert again.policies["ppo-mlp"].metrics == first.policies["ppo-mlp"].metrics
    assert again.wall_time_s < first.wall_time_s


def test_unavailable_certified_is_reported_not_faked(tmp_path: Path) -> None:
    budget = get_budget("smoke", timesteps=64, seeds=(0,), episodes=2, policies=("mlp",))
    bogus = tmp_path / "missing.json"
    config = CompareConfig(
        SMALL,
        tmp_path / "out",
        budget,
        controller_path=bogus,
        progress=False,
        plots=False,
        workers=1,
    )
    cert = run_compare(config).to_dict()["policies"]["certified"]
    assert not cert["available"] and "missing.json" in cert["reason"]
    assert cert["metrics"] == {} and cert["violations"] is None
    assert "pooled_ci95" not in cert and "synthesis" in cert


def test_evaluate_cli(small_run: tuple[Path, Comparison], tmp_path: Path) -> None:
    out, _ = small_run
    model = out / "ppo" / "mlp" / "seed0" / "model.zip"
    assert main(["evaluate", SMALL, "--controller", str(model), "--episodes", "2"]) == 2
    js = tmp_path / "eval.json"
    args = [
        "evaluate",
        SMALL,
        "--controller",
        str(model),
        "--trust-model",
        "--episodes",
        "2",
        "--json",
        str(js),
    ]
    assert main(args) == 0
    doc = json.loads(js.read_text())
    assert doc["episodes"] == 2 and len(doc["records"]) == 2
    assert main(["evaluate", SMALL, "--controller", "random", "--episodes", "2"]) == 0


def test_budgets_and_overrides() -> None:
    demo = get_budget("demo")
    assert demo.seeds == (0,)
    assert demo.policies == ("fullstate", "mlp", "framestack", "lstm", "belief", "shielded")
    full = get_budget("full")
    assert len(full.seeds) >= 5 and "mlp+shaping" in full.policies
    b = get_budget("demo", timesteps=123, seeds=[4], episodes=None)
    assert (b.timesteps, b.seeds, b.episodes) == (123, (4,), demo.episodes)
    with pytest.raises(ValueError, match="unknown budget"):
        get_budget("huge")
    with pytest.raises(ValueError, match="unknown PPO policy"):
        get_budget("demo", policies=["dqn"])


def test_compare_cli_rejects_unknown_env(tmp_path: Path) -> None:
    assert main(["compare", "ABoCD-Nope-v0", "--budget", "smoke", "--out", str(tmp_path)]) == 2


def test_compare_relative_out_outside_the_repository(tmp_path: Path, monkeypatch) -> None:
    """A relative --out run from another directory keeps the certified row; a missing
    certified controller makes the command exit 1."""
    monkeypatch.chdir(tmp_path)
    argv = [
        "compare",
        SMALL,
        "--budget",
        "smoke",
        "--timesteps",
        "64",
        "--seeds",
        "0",
        "--episodes",
        "2",
        "--policies",
        "mlp",
        "--no-plots",
        "--no-progress",
        "--synthesis-timeout",
        "60",
        "--out",
        "rel/out",
    ]
    assert main(argv) == 0
    doc = json.loads((tmp_path / "rel" / "out" / "compare.json").read_text())
    assert doc["policies"]["certified"]["available"], doc["policies"]["certified"]
    bad = [*argv[:-2], "--out", "rel/bad", "--controller", "missing.json"]
    assert main(bad) == 1


def test_compare_cli_runs_its_jobs_as_ray_tasks(tmp_path: Path, monkeypatch) -> None:
    """``abocd compare --ray ADDRESS`` hands training and evaluation to Ray (here a stand-in
    whose tasks run in another working directory) and still writes the whole compare.json."""
    import sys

    from fake_ray import FakeRay

    node = tmp_path / "node"
    node.mkdir()
    fake = FakeRay(node)
    monkeypatch.setitem(sys.modules, "ray", fake)
    out = tmp_path / "out"
    argv = [
        "compare",
        SMALL,
        "--budget",
        "smoke",
        "--timesteps",
        "64",
        "--seeds",
        "0",
        "--episodes",
        "2",
        "--policies",
        "mlp",
        "--no-plots",
        "--no-progress",
        "--no-certified",
        "--out",
        str(out),
        "--ray",
        "local",
    ]
    assert main(argv) == 0
    assert fake.inits and len(fake._done) >= 2, "training and evaluation did not go through Ray"
    doc = json.loads((out / "compare.json").read_text())
    assert doc["policies"]["ppo-mlp"]["episodes"] == 2
