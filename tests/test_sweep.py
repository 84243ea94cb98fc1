"""The PPO sweep (``baselines.evaluation.sweep``, ``scripts/sweep_ppo.py``): one record per
(setting, environment, seed), resumable, and a summary that counts the runs that learned."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from baselines.evaluation.sweep import SweepConfig, run_sweep, summarize

ENV = "ABoCD-PointTiles-v0"
SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "sweep_ppo.py"


def test_summary_counts_learned_runs_per_setting() -> None:
    def rec(setting: str, env: str, seed: int, rate: float) -> dict:
        return {
            "setting": setting,
            "env_id": env,
            "seed": seed,
            "timesteps": 100,
            "policy": "fullstate",
            "deterministic": {"satisfaction_rate": rate},
        }

    runs = {
        "a": rec("s1", "E1", 0, 0.95),
        "b": rec("s1", "E1", 1, 0.2),
        "c": rec("s1", "E2", 0, 0.9),
        "d": rec("s2", "E1", 0, 0.0),
        "old": {
            "env_id": "E1",
            "seed": 0,
            "timesteps": 100,  # the first sweep: no name
            "deterministic": {"satisfaction_rate": 1.0},
        },
    }
    table = summarize(runs)
    assert table["s1 @ 100"]["runs"] == 3 and table["s1 @ 100"]["learned"] == 2
    assert table["s1 @ 100"]["per_env"] == {
        "E1": {"seed0": 0.95, "seed1": 0.2},
        "E2": {"seed0": 0.9},
    }
    assert table["s2 @ 100"]["learned"] == 0
    assert table["old @ 100"]["learned"] == 1


def test_sweep_records_each_run_and_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, doc_path = tmp_path / "sweep", tmp_path / "sweep.json"
    config = SweepConfig(
        settings=("sb3-default-4env-ent0.01",),
        envs=(ENV,),
        seeds=(0, 1),
        timesteps=64,
        episodes=2,
        out=out,
        json_path=doc_path,
        command="test",
    )
    run_sweep(config)
    records = sorted((out / "records").glob("*.json"))
    assert len(records) == 2
    doc = json.loads(doc_path.read_text())
    row = doc["summary"]["sb3-default-4env-ent0.01 @ 64"]
    assert row["runs"] == 2 and set(row["per_env"][ENV]) == {"seed0", "seed1"}
    assert all(r["hyper"]["ent_coef"] == 0.01 for r in doc["runs"].values())
    assert doc["command"] == "test"
    capsys.readouterr()
    stamps = [p.stat().st_mtime_ns for p in records]
    assert run_sweep(config) == doc  # resumes: nothing retrained
    assert "0 runs to do, 2 recorded" in capsys.readouterr().out
    assert [p.stat().st_mtime_ns for p in records] == stamps
    # the script: argparse around the same call
    argv = ["--envs", ENV, "--seeds", "0,1", "--timesteps", "64", "--episodes", "2"]
    argv += ["--settings", "sb3-default-4env-ent0.01", "--out", str(out), "--json", str(doc_path)]
    done = subprocess.run([sys.executable, str(SCRIPT), *argv], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "0 runs to do, 2 recorded" in done.stdout
    assert [p.stat().st_mtime_ns for p in records] == stamps


def test_sweep_rejects_an_unknown_setting(tmp_path: Path) -> None:
    config = SweepConfig(("nope",), (ENV,), (0,), out=tmp_path, json_path=tmp_path / "s.json")
    with pytest.raises(ValueError, match="unknown settings"):
        run_sweep(config)
    argv = ["--settings", "nope", "--out", str(tmp_path), "--json", str(tmp_path / "s.json")]
    done = subprocess.run([sys.executable, str(SCRIPT), *argv], capture_output=True, text=True)
    assert done.returncode == 2 and "unknown settings" in done.stderr
    assert not (tmp_path / "s.json").exists()


def test_sweep_trains_the_lagrangian_variant_in_the_cost_mode(tmp_path: Path) -> None:
    """As the study does: the Lagrangian variant trains where a violation costs and the
    episode goes on (with the sweep's shaping beside it), and its multiplier is logged."""
    config = SweepConfig(
        settings=("wide-8env",),
        envs=(ENV,),
        seeds=(0,),
        timesteps=128,
        episodes=2,
        shaping=0.5,
        policy="lagrangian",
        out=tmp_path / "sweep",
        json_path=tmp_path / "sweep.json",
    )
    (run,) = run_sweep(config)["runs"].values()
    assert run["env_kwargs"] == {
        "distance_shaping": 0.5,
        "shaping_gamma": 0.995,  # wide-8env's gamma: the shaping discounts as PPO does
        "terminate_on_violation": False,
        "violation_penalty": 0.0,
    }
    assert list((tmp_path / "sweep").rglob("lagrangian_log.csv"))
