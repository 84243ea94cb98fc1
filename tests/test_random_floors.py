"""The seeded random floors (issue 24): deterministic, valid, and each kind what it says."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from abocd_gym.layout import loads
from abocd_gym.random_floors import KINDS, SYMBOLS, floor_text, random_floor

ROOT = Path(__file__).resolve().parents[1]
SEEDS = range(60)


def test_same_seed_same_floor_and_seeds_differ() -> None:
    assert floor_text(random_floor(5)) == floor_text(random_floor(5))
    texts = {floor_text(random_floor(s)) for s in SEEDS}
    assert len(texts) == len(SEEDS)


@pytest.mark.parametrize("seed", SEEDS)
def test_every_benchmark_floor_is_a_valid_layout(seed: int) -> None:
    floor = random_floor(seed)
    layout = loads(floor_text(floor), source=floor.name)  # validates
    assert layout.name == floor.name
    boxes = {r.proposition: r.box for r in layout.regions}
    assert set(boxes) == {"obstacle", "pickup", "dropoff"}
    for a in boxes.values():
        assert a.inside(layout.arena)
    for name in ("pickup", "dropoff"):
        assert not boxes[name].intersects(boxes["obstacle"])
    assert not boxes["pickup"].intersects(boxes["dropoff"])
    for box in boxes.values():
        assert not box.intersects(layout.start)
    assert len(floor.rows) == 12 and all(len(r) == 12 for r in floor.rows)


def test_the_benchmark_seeds_draw_every_kind_and_both_edges() -> None:
    floors = [random_floor(s) for s in SEEDS]
    assert {f.kind for f in floors} == set(KINDS)
    assert {f.on_grid for f in floors} == {True, False}


def _grid(floor) -> np.ndarray:
    return np.array([[SYMBOLS.index(c) for c in row] for row in floor.rows])


def test_each_kind_has_its_structure() -> None:
    seen = set()
    for s in SEEDS:
        f = random_floor(s)
        g = _grid(f)
        if f.kind.startswith("periodic"):
            p = int(f.kind[len("periodic")])
            assert (g[:, p:] == g[:, :-p]).all() and (g[p:, :] == g[:-p, :]).all()
            assert len(np.unique(g)) == p
            assert (0 in g) == f.kind.endswith("_plain")
        elif f.kind == "lookalike":
            assert (g[:, :6] != g[:, 6:]).sum() <= 1
        elif f.kind == "patches":
            # at most 8 patches: at most 8 runs of equal colour along every row
            assert all(1 + (row[1:] != row[:-1]).sum() <= 8 for row in g)
        seen.add(f.kind)
    assert seen == set(KINDS)


def test_edges_on_the_grid_or_off_it() -> None:
    for s in SEEDS:
        f = random_floor(s)
        k = (f.origin - 0.0625) / 0.125
        assert (abs(k - round(k)) < 1e-9) == f.on_grid


def test_an_off_grid_floor_has_cells_that_see_two_colours() -> None:
    from abocd_gym.ambiguity import layout_ambiguity

    on = next(s for s in SEEDS if random_floor(s).on_grid and not random_floor(s).regions_on_grid)
    off = next(s for s in SEEDS if not random_floor(s).on_grid)
    out = {}
    for s in (on, off):
        with tempfile.TemporaryDirectory() as d:
            path = Path(d) / "f.toml"
            path.write_text(floor_text(random_floor(s)))
            out[s] = layout_ambiguity(str(path), "ABoCD-Tiles-v0")
    assert out[on]["observation_ambiguous"] == 0
    assert out[off]["observation_ambiguous"] > 0.2 * out[off]["cells"]
    assert out[on]["cells"] == out[off]["cells"] == 48 * 48 * 4


@pytest.mark.parametrize("bad", [-1, 1.5, True, "3"])
def test_a_bad_seed_is_refused(bad: object) -> None:
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        random_floor(bad)  # type: ignore[arg-type]


def test_the_command_writes_the_floor(tmp_path: Path) -> None:
    out = tmp_path / "f.toml"
    cmd = [sys.executable, "-m", "abocd", "random-floor", "11", "-o", str(out)]
    subprocess.run(cmd, check=True, cwd=ROOT)
    assert out.read_text() == floor_text(random_floor(11))
    bad = subprocess.run(
        [sys.executable, "-m", "abocd", "random-floor", "-3"], capture_output=True, text=True
    )
    assert bad.returncode == 2 and "not a seed" in bad.stderr and bad.stderr.count("\n") == 1


def test_the_environment_takes_a_random_floor(tmp_path: Path) -> None:
    import gymnasium as gym

    import abocd_gym  # noqa: F401

    path = tmp_path / "f.toml"
    path.write_text(floor_text(random_floor(2)))
    env = gym.make("ABoCD-Tiles-v0", layout=str(path))
    obs, info = env.reset(seed=0)
    assert env.unwrapped.layout.name == "random0002"
    env.close()


def _bench():
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "bench_random_floors", ROOT / "scripts" / "bench_random_floors.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _row(seed: int, verdict: str, seconds: float, mib: float, kind: str = "random") -> dict:
    return {
        "seed": seed,
        "kind": kind,
        "tile_edges": "on",
        "region_edges": "off",
        "layout": f"random{seed:04d}",
        "cells": 9216,
        "ambiguous": 100 * seed,
        "ambiguous_share": seed / 100,
        "verdict": verdict,
        "seconds": seconds,
        "peak_mib": mib,
        "knowledge_sets": None,
        "positions": None,
        "controller_states": None,
        "certificate": None,
    }


def test_the_benchmark_counts_every_floor_and_the_goal(tmp_path: Path) -> None:
    bench = _bench()
    assert tuple(range(60)) == bench.SEEDS
    rows = [
        _row(0, "certified", 10.0, 500.0),
        _row(1, "unrealizable", 70.0, 500.0, "lookalike"),  # decided, past the goal's 60 s
        _row(2, "certified", 20.0, 3000.0),  # decided, past the goal's 2 GiB
        _row(3, "undecided: timeout", 60.2, 900.0, "periodic3"),
    ]
    s = bench.summary(rows)
    assert (s["floors"], s["decided"], s["certified"], s["unrealizable"]) == (4, 3, 2, 1)
    assert s["within_goal"] == 1 and s["decided_share"] == 0.75
    assert s["median_seconds"] == 40.1 and s["median_seconds_decided"] == 20.0
    assert s["kinds"]["random"] == {"floors": 2, "decided": 2}
    assert s["kinds"]["periodic3"] == {"floors": 1, "decided": 0}
    doc = {
        "engine": "knowledge",
        "limits": {"timeout_s": 60.0, "max_memory": "4G"},
        "date": "2026-12-21",
        "load": "1.0-2.0",
        "rows": rows,
    }
    out = tmp_path / "r.json"
    out.write_text(__import__("json").dumps(doc))
    md, png = tmp_path / "r.md", tmp_path / "r.png"
    argv = ["--replot", "--out", str(out), "--md", str(md), "--plot", str(png)]
    assert bench.main(argv) == 0
    text = md.read_text()
    assert text.startswith("3 of 4 floors decided (2 certified, 1 unrealizable); 1 within 60 s")
    assert "| random | 2 | 2 |" in text and "| periodic3 | 1 | 0 |" in text  # per kind
    assert all(f"| {r['seed']} | {r['kind']} |" in text for r in rows)  # every seed
    assert png.stat().st_size > 10_000
