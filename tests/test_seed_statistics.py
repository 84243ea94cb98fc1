"""Statistics over training seeds (``baselines.evaluation.study.seed_statistics``, rliable) and
the study table that shows them, with old records (no per-episode arrays, unseeded sampling)
and new ones side by side."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rliable")

from baselines.evaluation.budgets import get_budget  # noqa: E402
from baselines.evaluation.metrics import (  # noqa: E402
    SAMPLING_SEEDED,
    EpisodeRecord,
    metrics_from_records,
)
from baselines.evaluation.study.digest import run_digest  # noqa: E402
from baselines.evaluation.study.plan import StudySettings, plan_runs  # noqa: E402
from baselines.evaluation.study.plots import profile_plot  # noqa: E402
from baselines.evaluation.study.records import (  # noqa: E402
    RECORD_SCHEMA,
    RecordError,
    per_episode_of,
    read_record,
    sampling_of,
    satisfied_at,
)
from baselines.evaluation.study.result import study_result  # noqa: E402
from baselines.evaluation.study.seed_statistics import (  # noqa: E402
    performance_profiles,
    seed_estimates,
    seeded_numpy,
)
from baselines.evaluation.study.table import UNSEEDED_MARK, study_markdown  # noqa: E402

ENV = "ABoCD-PointTiles-v0"
SPREAD = [0.1, 0.5, 0.93, 0.97, 0.2]


def test_point_estimates_are_rliables_iqm_and_mean() -> None:
    est = seed_estimates(SPREAD, reps=2_000)
    # 5 seeds: the IQM (25 % cut at each end) is the mean of the middle three
    assert est.iqm.point == pytest.approx((0.2 + 0.5 + 0.93) / 3)
    assert est.mean.point == pytest.approx(np.mean(SPREAD))
    for e in (est.iqm, est.mean):
        assert e.contains(e.point)
        assert min(SPREAD) <= e.low < e.point < e.high <= max(SPREAD)
    assert est.n_seeds == 5


def test_the_interval_widens_with_the_spread_of_the_seeds() -> None:
    widths = []
    for s in (0.02, 0.1, 0.3):
        est = seed_estimates([0.5 - s, 0.5 - s / 2, 0.5, 0.5 + s / 2, 0.5 + s], reps=2_000)
        assert est.mean.contains(0.5) and est.iqm.contains(0.5)
        widths.append(est.mean.high - est.mean.low)
    assert widths[0] < widths[1] < widths[2]


def test_bootstrap_is_seeded_and_leaves_the_global_generator_alone() -> None:
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    a = seed_estimates(SPREAD, reps=500)
    assert np.array_equal(np.random.get_state()[1], before)
    np.random.seed(999)  # another global state: the same intervals
    assert seed_estimates(SPREAD, reps=500) == a
    # the resampling does depend on the seed given (rliable draws from the global generator)
    eight = [0.05, 0.2, 0.33, 0.41, 0.58, 0.7, 0.84, 0.99]
    runs = {seed_estimates(eight, reps=300, seed=s).mean for s in (0, 1, 2)}
    assert len(runs) > 1


def test_alike_seeds_and_one_seed_give_a_point() -> None:
    est = seed_estimates([0.0] * 5)
    assert (est.iqm.low, est.iqm.high, est.mean.point) == (0.0, 0.0, 0.0)
    one = seed_estimates([0.7])
    assert (one.n_seeds, one.mean.low, one.mean.high) == (1, 0.7, 0.7)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        seed_estimates([0.5, 1.5])
    with pytest.raises(ValueError, match="no seeds"):
        seed_estimates([])


def test_performance_profile_is_the_share_of_seeds_above_tau() -> None:
    taus = np.array([0.0, 0.5, 0.99, 1.0])
    prof = performance_profiles({"a": [1.0, 1.0, 0.0, 1.0, 1.0], "b": [0.0] * 5}, taus=taus)
    assert prof.profiles["a"].tolist() == pytest.approx([0.8, 0.8, 0.8, 0.0])
    assert prof.profiles["b"].tolist() == [0.0] * 4
    assert np.all(prof.low["a"] <= prof.profiles["a"] + 1e-12)
    assert np.all(prof.profiles["a"] <= prof.high["a"] + 1e-12)
    assert prof.high["a"][1] - prof.low["a"][1] > 0.3  # one seed in five failing: wide band
    assert np.array_equal(prof.low["b"], prof.high["b"])
    with seeded_numpy(5):
        x = np.random.random()
    with seeded_numpy(5):
        assert np.random.random() == x


# ---- the study table on synthetic records --------------------------------------------------


def _episodes(n: int, satisfied: int, violating: int, seed0: int = 10_000) -> list[EpisodeRecord]:
    out = []
    for i in range(n):
        viol = 2 if i >= n - violating else 0
        sat = i < satisfied and viol == 0
        out.append(
            EpisodeRecord(
                seed0 + i,
                30,
                0.0,
                float(viol),
                viol,
                3 if sat else 1,
                sat,
                False,
                first_violation_step=7 if viol else None,
            )
        )
    return out


def _summary(n: int, sat: int, viol: int, new: bool, sampled: bool) -> dict[str, Any]:
    m = metrics_from_records(
        _episodes(n, sat, viol),
        seed=10_000,
        k_cycles=2,
        sampling=SAMPLING_SEEDED if sampled else "deterministic",
    )
    return m.record_summary() if new else m.summary()


def _write_study(root: Path, new_records: set[str]) -> Any:
    budget = get_budget(
        "smoke",
        timesteps=256,
        seeds=(0, 1, 2, 3, 4),
        episodes=20,
        policies=("mlp", "fullstate"),
        synthesis_timeout_s=30.0,
    )
    s = StudySettings.of(budget)
    det = {"ppo-mlp": [0, 0, 0, 0, 0], "ppo-fullstate": [20, 20, 0, 20, 20]}
    sto = {"ppo-mlp": [0, 0, 0, 0, 0], "ppo-fullstate": [12, 10, 0, 14, 9]}
    for run in plan_runs(ENV, budget):
        new = run.name in new_records
        i = run.seed or 0
        if run.kind == "learned":
            evals = {
                "deterministic": _summary(20, det[run.row][i], 0, new, False),
                "stochastic": _summary(20, sto[run.row][i], 5 + i, new, True),
            }
            extra = {"training": {"wall_time_s": 1.0, "violating_episodes": 3, "episodes": 9}}
        else:
            ok = run.kind == "certified"
            evals = {"deterministic": _summary(20, 20 if ok else 0, 0 if ok else 20, new, False)}
            extra = {"synthesis": {"wall_time_s": 2.0}} if ok else {}
        doc = {
            "schema": RECORD_SCHEMA,
            "env_id": ENV,
            "row": run.row,
            "variant": run.variant,
            "seed": run.seed,
            "kind": run.kind,
            "digest": run_digest(run, s),
            "settings": {},
            "eval": evals,
            "wall_time_s": 10.0,
            "load_avg": {"start": [1.0, 1.0, 1.0], "end": [1.5, 1.0, 1.0]},
            "machine": {"host": "test", "cpus": 2, "nice": 0},
            "finished_utc": "2026-01-01T00:00:00Z",
            **extra,
        }
        path = run.record_path(root)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(doc))
    return budget


def _line(md: str, start: str) -> str:
    return next(x for x in md.splitlines() if x.startswith(start))


def test_old_records_tabulate_with_labels_and_unseeded_footnote(tmp_path: Path) -> None:
    budget = _write_study(tmp_path, new_records=set())  # every record predates the new keys
    md = study_markdown(ENV, budget, tmp_path)
    assert "satisfied (det.), pooled episodes" in md and "viol. ep. (sampled)" in md
    full = _line(md, "| ppo-fullstate |")
    assert "80% [" in full and UNSEEDED_MARK in full  # pooled over 100 episodes, unseeded
    assert f"{UNSEEDED_MARK} sampled actions not seeded per episode" in md
    assert "(one policy)" in _line(md, "| certified |")
    # over seeds: IQM of 100/100/0/100/100 is 100 %, the mean 80 % with a wide interval
    seeds = [x for x in md.splitlines() if x.startswith("| ppo-fullstate | 5 |")][0]
    cells = [c.strip() for c in seeds.split("|")[1:-1]]
    assert cells[2].startswith("100% [") and cells[3].startswith("80% [")
    lo = float(cells[3].split("[")[1].split("-")[0])
    assert lo <= 40  # the pooled Wilson interval would say >= 70
    assert "one policy: 100% [" in _line(md, "| certified | 1 |")
    # the seed-level test, raw and Holm-adjusted (one test: the same)
    test = _line(md, "| ppo-mlp | 0 / 0")
    assert test.rstrip(" |").split("|")[-2:] == [" 0.0476 ", " 0.0476"]
    # sampled violation share: mean over seeds of 5..9 of 20 episodes
    assert "35%" in _line(md, "| ppo-mlp |")


def test_new_records_keep_episodes_and_lose_the_footnote(tmp_path: Path) -> None:
    names = {r.name for r in plan_runs(ENV, _write_study(tmp_path, set()))}
    budget = _write_study(tmp_path, new_records=names)
    md = study_markdown(ENV, budget, tmp_path)
    assert UNSEEDED_MARK not in md
    rec = read_record(tmp_path / ENV / "ppo-mlp-seed3.json")
    sto = rec["eval"]["stochastic"]
    assert sampling_of(sto) == SAMPLING_SEEDED
    assert sampling_of(rec["eval"]["deterministic"], sampled=False) == "deterministic"
    arrays = per_episode_of(sto)
    assert arrays is not None and len(arrays["seed"]) == 20
    assert sum(v > 0 for v in arrays["violation_steps"]) == 8
    assert {x for x in arrays["first_violation_step"] if x is not None} == {7}
    # another threshold from the kept episodes: >= 1 cycle, 2 violating steps allowed
    assert sum(satisfied_at(arrays, 2)) == sum(arrays["satisfied"])
    assert sum(satisfied_at(arrays, 1, max_violation_steps=2)) == 20
    old = read_record(tmp_path / ENV / "random.json")
    assert per_episode_of(old["eval"]["deterministic"]) is not None
    assert profile_plot(study_result(ENV, budget, tmp_path), tmp_path / "p.png")
    assert (tmp_path / "p.png").stat().st_size > 0


def test_old_and_new_records_tabulate_together(tmp_path: Path) -> None:
    new = {f"ppo-fullstate-seed{i}" for i in range(5)} | {"certified", "ppo-mlp-seed0"}
    budget = _write_study(tmp_path, new_records=new)
    md = study_markdown(ENV, budget, tmp_path)
    assert "**12 of 12 planned runs complete**" in md
    assert UNSEEDED_MARK not in _line(md, "| ppo-fullstate |")  # every seed seeded
    assert UNSEEDED_MARK in _line(md, "| ppo-mlp |")  # four of its seeds are old
    assert "80% [" in _line(md, "| ppo-fullstate |")
    assert f"{UNSEEDED_MARK} sampled actions not seeded" in md


def test_per_episode_arrays_of_the_wrong_length_are_refused(tmp_path: Path) -> None:
    budget = _write_study(tmp_path, new_records={"ppo-mlp-seed0"})
    path = tmp_path / ENV / "ppo-mlp-seed0.json"
    doc = json.loads(path.read_text())
    doc["eval"]["stochastic"]["per_episode"]["cycles"].pop()
    path.write_text(json.dumps(doc))
    with pytest.raises(RecordError, match="stochastic evaluation's per-episode arrays"):
        read_record(path)
    res = study_result(ENV, budget, tmp_path)
    assert any("ppo-mlp-seed0.json" in m for m in res.refused)
