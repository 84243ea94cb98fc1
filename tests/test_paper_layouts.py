"""The paper-form layout family (issue 13): tiles larger than cells, edges and regions off the
grid, the ambiguity counter, the compass sensor and ``ABoCD-PaperTiles-v0``."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import abocd_gym
from abocd_gym.ambiguity import ambiguous_cells, layout_ambiguity
from abocd_gym.compass import with_compass
from abocd_gym.layout import load
from abocd_gym.paper_layouts import stale_layouts, write_family
from abocd_gym.sensors import CompassSensor
from synthesis.abstraction.grid import UniformGrid
from synthesis.finite_system import from_successor_lists

ROOT = Path(__file__).resolve().parents[1]
OFF_GRID = ("paper3x3", "paper4x4", "paper6x6", "paper4x4_strip", "paper8x4_lookalike")
ON_GRID = ("paper3x3_ongrid", "paper4x4_ongrid", "paper6x6_ongrid")


def make(env_id: str, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kw)


def _on_cell_edge(v: float, eta: float = 0.125) -> bool:
    k = (v - eta / 2) / eta
    return abs(k - round(k)) < 1e-9


def test_shipped_family_is_what_the_generator_writes(tmp_path: Path) -> None:
    assert stale_layouts() == []
    written = write_family(tmp_path)
    assert [p.read_bytes() for p in written] == [
        (ROOT / "abocd_gym" / "layouts" / p.name).read_bytes() for p in written
    ]
    written[0].write_text("edited", encoding="utf-8")
    assert stale_layouts(tmp_path) == [written[0].name]


@pytest.mark.parametrize("name", OFF_GRID + ON_GRID + ("paper8x4",))
def test_tiles_are_larger_than_cells_and_regions_cut_cells(name: str) -> None:
    lay = load(name)
    assert lay.grid is not None and min(lay.grid.size) >= 4 * 0.125
    for r in lay.regions:  # region edges are never cell edges
        assert not any(_on_cell_edge(v) for v in r.box.lo + r.box.hi), r
    edges = [lay.grid.origin[0] + k * lay.grid.size[0] for k in range(3)]
    assert all(_on_cell_edge(v) for v in edges) == (name in ON_GRID)
    assert _on_cell_edge(lay.arena.lo[0]) == (name in ON_GRID)


@pytest.mark.parametrize("name", OFF_GRID + ON_GRID)
def test_ambiguous_share(name: str) -> None:
    """Off the grid >= 40 % of the cells meet two tiles or cut a region; on the grid no cell
    sees two colours (only regions cut cells)."""
    a = layout_ambiguity(name)
    if name in ON_GRID:
        assert a["observation_ambiguous"] == 0 and a["predicate_ambiguous"] > 0
    else:
        assert a["ambiguous_share"] >= 0.40 and a["observation_share"] >= 0.30
    assert a["ambiguous"] <= a["observation_ambiguous"] + a["predicate_ambiguous"]


def test_ambiguous_cells_counts_both_maps() -> None:
    obs = [[1, 0], [1, 1], [0, 1], [1, 1]]
    may = [[1, 0], [1, 0], [1, 1], [0, 0]]
    must = [[1, 0], [0, 0], [1, 0], [0, 0]]
    s = from_successor_lists(
        [[[0]], [[1]], [[2]], [[3]]],
        np.array(obs, bool),
        ("a", "b"),
        np.array(may, bool),
        np.array(must, bool),
        [0],
    )
    a = ambiguous_cells(s)
    assert (a["observation_ambiguous"], a["predicate_ambiguous"], a["ambiguous"]) == (2, 2, 3)
    assert a["predicate_ambiguous_by_proposition"] == {"a": 1, "b": 1}
    assert a["ambiguous_share"] == 0.75


def test_lookalike_halves_read_the_same_colours() -> None:
    """Every point of the west half reads the colour of the point 4 m east of it, and the
    start row holds such pairs (what makes the layout unrealizable)."""
    env = make("ABoCD-Tiles-v0", layout="paper8x4_lookalike").unwrapped
    lay = env.layout
    half = (lay.arena.hi[0] - lay.arena.lo[0]) / 2
    rng = np.random.default_rng(0)  # random points: none on a tile edge, where x + 4 rounds
    pts = rng.uniform(lay.arena.lo, (lay.arena.lo[0] + half, lay.arena.hi[1]), size=(4000, 2))
    for x, y in pts:
        assert env._lookup((x, y)) == env._lookup((x + half, y))
    assert lay.start.hi[0] - lay.start.lo[0] > half
    assert not lay.boxes("pickup")[0].intersects(lay.boxes("dropoff")[0])
    assert lay.boxes("pickup")[0].hi[0] < lay.arena.lo[0] + half
    assert lay.boxes("dropoff")[0].lo[0] > lay.arena.lo[0] + half


def test_paper_tiles_env_is_the_paper_form() -> None:
    assert "ABoCD-PaperTiles-v0" in abocd_gym.ENV_IDS
    env = make("ABoCD-PaperTiles-v0").unwrapped
    assert env.layout.name == "paper4x4" and env.heading_lattice
    p = env.control_problem
    assert tuple(UniformGrid(p.state_lb, p.state_ub, p.eta, p.periodic).n) == (32, 32, 4)
    a = layout_ambiguity("paper4x4", "ABoCD-PaperTiles-v0")
    assert a["cells"] == 4096 and a["ambiguous_share"] >= 0.45
    # the same robot and task as ABoCD-Tiles-v0
    ref = make("ABoCD-Tiles-v0").unwrapped.control_problem
    assert p.inputs == ref.inputs and p.disturbance == ref.disturbance
    assert p.formula == ref.formula and p.tau == ref.tau


def test_compass_sectors() -> None:
    c = CompassSensor(4, -math.pi / 4)  # sectors centred on east, north, west, south
    assert c.read(np.array([0.0, math.pi / 2, math.pi, -math.pi / 2])).tolist() == [0, 1, 2, 3]
    assert c.read(np.array([math.pi / 4, -math.pi / 4 - 1e-9])).tolist() == [1, 3]
    e = math.pi / 8
    lo = -math.pi + np.arange(16) * e - e / 2
    aligned = CompassSensor(4, -3 * math.pi / 16)  # sector edges on heading-cell edges
    assert aligned.meeting(lo, lo + e).sum(axis=1).tolist() == [1] * 16
    closed = aligned.meeting(lo, lo + e, closed=True).sum(axis=1).tolist()
    assert sorted(closed) == [1] * 12 + [2] * 4
    assert c.meeting(lo, lo + e).sum(axis=1).tolist().count(2) == 4  # edges at cell centres
    with pytest.raises(ValueError, match="sectors"):
        CompassSensor(0)


def test_with_compass_is_the_product_observation() -> None:
    p = make("ABoCD-Tiles-v0", layout="paper3x3").unwrapped.control_problem
    from synthesis.abstraction.problem_abstraction import abstract_problem, problem_grid

    s = abstract_problem(p)
    grid = problem_grid(p)
    c = with_compass(s, grid, CompassSensor(4, -math.pi / 4))
    assert c.n_observations == 5 * 4 and c.n_transitions == s.n_transitions
    colours = c.observations.reshape(s.n_states, 5, 4).any(axis=2)
    assert np.array_equal(colours, s.observations)
    # on the quarter-turn lattice every heading cell is centred on a sector: one sector each
    assert (c.observations.reshape(s.n_states, 5, 4).any(axis=1).sum(axis=1) == 1).all()
    with pytest.raises(ValueError, match="3-dimensional"):
        with_compass(s, UniformGrid((0, 0), (1, 1), (0.5, 0.5)), CompassSensor(4))


@pytest.mark.slow
def test_on_grid_paper_layout_certifies() -> None:
    """The 3 m x 3 m on-grid member is certified by the default engine (about 2 s)."""
    from synthesis.abstraction.problem_abstraction import abstract_problem
    from synthesis.certificate import certify
    from synthesis.engines.registry import synthesize

    p = make("ABoCD-Tiles-v0", layout="paper3x3_ongrid").unwrapped.control_problem
    s = abstract_problem(p)
    res = synthesize(s, p.formula, timeout=120)
    assert res.realizable and certify(s, res.mealy, p.formula).ok


def test_size_option_writes_one_larger_floor_of_the_form(tmp_path: Path) -> None:
    import subprocess
    import sys

    script = ROOT / "scripts" / "make_paper_layouts.py"
    run = [sys.executable, str(script), "--out", str(tmp_path)]
    done = subprocess.run([*run, "--size", "16", "16"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lay = load(str(tmp_path / "paper16x16.toml"))
    assert (lay.arena.hi[0] - lay.arena.lo[0], lay.arena.hi[1] - lay.arena.lo[1]) == (16, 16)
    assert lay.grid is not None and lay.grid.size == (0.5, 0.5)
    assert not _on_cell_edge(lay.arena.lo[0])  # off the grid, as paper6x6
    for bad, says in ((["--size", "2", "5"], "at least 3 m"), (["--size", "6.2", "6"], "0.5 m")):
        done = subprocess.run([*run, *bad], capture_output=True, text=True)
        assert done.returncode == 2 and says in done.stderr
    missing = tmp_path / "nowhere"
    done = subprocess.run(
        [sys.executable, str(script), "--out", str(missing), "--size", "6", "6"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and "is not a folder" in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["paper16x16.toml"]
