"""ControlProblem -> FiniteSystem: observation and predicate maps, initial cells, wrap-around."""

from __future__ import annotations

import numpy as np
import pytest

from synthesis.abstraction.errors import ProblemAbstractionError
from synthesis.abstraction.maps import (
    measurement_cell,
    measurement_cells,
    measurement_grid,
    measurement_quantizer,
    observation_map,
    rounding_edges,
    tile_observations,
    tile_reading,
)
from synthesis.abstraction.problem_abstraction import (
    abstract_problem,
    build_problem_abstraction,
    problem_grid,
)
from synthesis.examples.robots import example_point_robot, example_unicycle
from synthesis.problem import Box, NoisyPositionSensor


def _cell(grid, pt) -> int:
    return int(grid.points_to_ids(np.array([pt], dtype=float))[0])


def test_point_robot_system_is_valid_and_maps_are_right() -> None:
    p = example_point_robot()
    pa = build_problem_abstraction(p)
    fs = pa.to_finite_system()
    fs.validate()
    g = pa.grid
    assert fs.n_states == g.size == 21 * 21 and fs.n_inputs == 9
    assert fs.propositions == ("dropoff", "obstacle", "pickup")
    assert fs.meta["problem"] == "example-point" and fs.meta["eta"] == (0.2, 0.2)
    i_obs, i_pick = fs.propositions.index("obstacle"), fs.propositions.index("pickup")
    # a cell inside pick-up must, one partly inside may only, one far away neither
    inside, partly, far = _cell(g, (0.4, 3.4)), _cell(g, (0.2, 3.4)), _cell(g, (2.0, 1.0))
    assert fs.pred_must[inside, i_pick] and fs.pred_may[inside, i_pick]
    assert fs.pred_may[partly, i_pick] and not fs.pred_must[partly, i_pick]
    assert not fs.pred_may[far, i_pick] and not fs.pred_may[far, i_obs]
    # cells sticking out of the arena may be outside (obstacle); the obstacle box is seen
    corner = _cell(g, (0.0, 0.0))
    assert fs.pred_may[corner, i_obs] and not fs.pred_must[corner, i_obs]
    assert fs.pred_may[_cell(g, (2.0, 2.0)), i_obs]
    # observation map: inside the red tile only red; on its edge red or plain
    red = fs.observation_names.index("red")
    assert list(fs.observation_set(_cell(g, (0.4, 0.4)))) == [red]
    assert set(fs.observation_set(_cell(g, (1.0, 0.4)))) == {0, red}
    assert list(fs.observation_set(far)) == [0]
    # initial cells: those meeting the start box [1, 1.3]^2
    idx = g.ids_to_indices(fs.initial)
    assert sorted(map(tuple, idx.tolist())) == [(i, j) for i in (5, 6, 7) for j in (5, 6, 7)]
    # leaving the arena disables the input: moving west from x = 0.2 leaves [0, 4]
    west = p.input_names.index("d180")
    assert not fs.enabled(_cell(g, (0.2, 2.0)))[west]
    assert (
        fs.enabled(_cell(g, (0.4, 2.0)))[west] is np.True_ or fs.enabled(_cell(g, (0.6, 2.0)))[west]
    )


def test_tile_observation_boundary_modes() -> None:
    import dataclasses

    from synthesis.problem import TileSensor

    # a tile whose edges are cell edges, [0.1, 0.9]^2 as the grid rounds (the float nearest 0.1
    # may round into the cell below: see test_interior_map_follows_the_grid_rounding_in_floats)
    g = problem_grid(example_point_robot())
    e = rounding_edges(g, 0)
    tile = Box((e[1], e[1]), (e[5], e[5]))
    p = dataclasses.replace(
        example_point_robot(), sensor=TileSensor(("plain", "red"), ((tile, 1),))
    )
    closed, _ = observation_map(p, g, boundary="closed")
    interior, _ = observation_map(p, g, boundary="interior")
    assert np.all(closed >= interior) and interior.any(axis=1).all()
    inner, rim, edge = _cell(g, (0.4, 0.4)), _cell(g, (0.2, 0.4)), _cell(g, (0.0, 0.4))
    assert closed[inner].tolist() == interior[inner].tolist() == [False, True]
    assert closed[rim].tolist() == [True, True] and interior[rim].tolist() == [False, True]
    assert closed[edge].tolist() == [True, True] and interior[edge].tolist() == [True, False]
    assert (closed.sum(axis=1) > 1).sum() > (interior.sum(axis=1) > 1).sum() == 0
    with pytest.raises(ProblemAbstractionError):
        observation_map(p, g, boundary="fuzzy")
    # the point semantics: inside a tile its colour, elsewhere plain
    obs = tile_observations(p.sensor, np.array([[0.5, 0.5], [2.0, 2.0], [e[5] - 1e-9, 0.5]]))
    assert obs.tolist() == [[False, True], [True, False], [False, True]]


def test_interior_map_follows_the_grid_rounding_in_floats() -> None:
    """eta = 0.2 is not a float: the floats just below a tile edge written as 0.1 may round
    into the cell above it. The interior map then lets that cell read plain floor, as the
    half-open sensor does there; a zero-width tile is refused."""
    import dataclasses

    from synthesis.problem import TileSensor

    base = example_point_robot()
    g = problem_grid(base)
    e = rounding_edges(g, 0)
    tile = Box((0.1, 0.1), (0.9, 0.9))
    p = dataclasses.replace(base, sensor=TileSensor(("plain", "red"), ((tile, 1),)))
    h, _ = observation_map(p, g, boundary="interior")
    for x in (e[1], float(np.nextafter(e[1], np.inf)), 0.1, 0.3, e[5], 0.9):
        pt = np.array([[x, 0.5], [0.5, x], [x, x]])
        cells = g.points_to_ids(pt, check=False)
        assert h[cells, tile_reading(p.sensor, pt)].all(), x
    line = TileSensor(("plain", "red"), ((Box((0.1, 0.1), (0.9, 0.1)), 1),))
    with pytest.raises(ProblemAbstractionError, match="zero width"):
        observation_map(dataclasses.replace(base, sensor=line), g, boundary="interior")


def test_noisy_position_gamma_and_observation_map() -> None:
    p = example_point_robot(noisy=True)
    fs = abstract_problem(p)
    sensor = p.sensor
    assert isinstance(sensor, NoisyPositionSensor)
    mg = measurement_grid(sensor)
    assert fs.n_observations == mg.size == 9 * 9
    # gamma: a measurement maps to its measurement cell, clipped at the border
    assert measurement_cell(sensor, np.array([0.1, 0.1])) == 0
    assert measurement_cell(sensor, np.array([-5.0, -5.0])) == 0
    assert measurement_cell(sensor, np.array([4.2, 4.2])) == mg.size - 1
    q = measurement_quantizer(p)
    assert q(np.array([2.1, 0.1], dtype=np.float32)) == measurement_cell(p, [2.1, 0.1])
    ys = np.random.default_rng(0).uniform(-0.2, 4.2, (500, 2))
    k = measurement_cells(sensor, ys)
    assert np.array_equal(k, mg.points_to_ids(ys, check=False))
    # a cell's observations are the measurement cells within epsilon
    g = problem_grid(p)
    c = _cell(g, (2.0, 2.0))
    ids = fs.observation_set(c)
    centres = mg.ids_to_points(ids)
    assert np.all(np.abs(centres - 2.0) <= 0.1 + 0.15 + 0.5 + 1e-9)
    # [1.75, 2.25] up to rounding: the cells of 2.0 and 2.5 surely, of 1.5 by rounding
    must = mg.points_to_ids(np.array([[2.0, 2.0], [2.5, 2.0], [2.0, 2.5], [2.5, 2.5]]))
    assert set(must) <= set(ids) and len(ids) in (4, 6, 9)


def test_unicycle_periodic_heading_wraps() -> None:
    p = example_unicycle()
    pa = build_problem_abstraction(p)
    g = pa.grid
    assert tuple(g.n) == (13, 13, 16) and g.periodic == (2,)
    a = pa.abstraction
    turn = p.inputs.index((0.0, 1.0))
    # turning left from the last heading cell reaches the first heading cells
    c = int(g.indices_to_ids(np.array([[6, 6, 15]]))[0])
    heads = set(g.ids_to_indices(a.successors(c, turn))[:, 2])
    assert 0 in heads and 15 not in heads or 0 in heads
    assert all(h in (15, 0, 1, 2) for h in heads)
    # initial cells: heading cell of 0 only (start heading [-0.15, 0.15] within one cell)
    init_heads = set(g.ids_to_indices(pa.initial)[:, 2])
    assert init_heads == {8}
    fs = pa.to_finite_system()
    assert fs.n_transitions == a.n_transitions
    assert fs.meta["ambiguous_cells"] >= 0


def test_bad_problems_raise() -> None:
    p = example_point_robot()
    with pytest.raises(ValueError):
        abstract_problem(p, eta=(0.0, 0.2))
    import dataclasses

    bad = dataclasses.replace(p, start=Box((10.0, 10.0), (11.0, 11.0)))
    with pytest.raises(ProblemAbstractionError, match="start"):
        abstract_problem(bad)


def test_cli_abstract_prints_and_writes_json(tmp_path, capsys) -> None:
    gymnasium = pytest.importorskip("gymnasium")
    import abocd_gym  # noqa: F401

    if "ABoCD-PointTiles-v0" not in gymnasium.registry:
        pytest.skip("environments not registered")
    from abocd.cli import main

    out = tmp_path / "abs.json"
    assert main(["abstract", "ABoCD-PointTiles-v0", "--json", str(out)]) == 0
    import json

    data = json.loads(out.read_text())
    assert data["cells"] > 0 and data["transitions"] > 0 and data["inputs"] > 0
    assert "transitions" in capsys.readouterr().out
    assert main(["abstract", "ABoCD-Nope-v0"]) == 2
    # the default follows the environment's sensor convention (half-open tile edges on Tiles-v0:
    # no cell is ambiguous); forcing closed edges makes the cells along tile edges ambiguous
    own, closed = tmp_path / "own.json", tmp_path / "closed.json"
    assert main(["abstract", "ABoCD-Tiles-v0", "--json", str(own)]) == 0
    args = ["abstract", "ABoCD-Tiles-v0", "--observation-boundary", "closed", "--json", str(closed)]
    assert main(args) == 0
    assert json.loads(own.read_text())["ambiguous_cells"] == 0
    assert json.loads(closed.read_text())["ambiguous_cells"] > 0
