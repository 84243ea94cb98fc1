"""UniformGrid: SCOTS v0.2's grid semantics, conversions, periodic dimensions."""

from __future__ import annotations

import numpy as np
import pytest

from synthesis.abstraction.grid import GridError, UniformGrid, llround, smallest_uint


def test_llround_rounds_half_away_from_zero() -> None:
    assert [llround(v) for v in (0.5, 1.5, 2.5, -0.5, -2.5, 0.49999999999999994)] == [
        1,
        2,
        3,
        -1,
        -3,
        0,
    ]


def test_vehicle_grids_match_scots() -> None:
    ss = UniformGrid((0, 0, -3.5), (10, 10, 3.5), (0.2, 0.2, 0.2))
    assert tuple(ss.n) == (51, 51, 35)
    assert ss.size == 91035
    assert ss.first[0] == 0.0 and ss.first[2] == pytest.approx(-3.4)
    assert ss.last[2] == pytest.approx(3.4)
    ig = UniformGrid((-1, -1), (1, 1), (0.3, 0.3))
    assert tuple(ig.n) == (7, 7)
    vals = np.unique(np.round(ig.points(), 12))
    assert np.allclose(vals, np.arange(-3, 4) * 0.3)
    assert not np.any(np.isclose(np.abs(ig.points()), 1.0))


def test_ids_dimension_zero_fastest_and_round_trips() -> None:
    g = UniformGrid((0, 0, -3.5), (10, 10, 3.5), (0.2, 0.2, 0.2))
    assert tuple(g.ids_to_indices(np.array([1]))[0]) == (1, 0, 0)
    assert tuple(g.ids_to_indices(np.array([51]))[0]) == (0, 1, 0)
    assert tuple(g.ids_to_indices(np.array([51 * 51]))[0]) == (0, 0, 1)
    rng = np.random.default_rng(0)
    ids = rng.integers(0, g.size, 5000)
    idx = g.ids_to_indices(ids)
    assert np.array_equal(g.indices_to_ids(idx), ids)
    pts = g.ids_to_points(ids)
    assert np.array_equal(g.points_to_ids(pts), ids)
    # centres are first + k * eta, evaluated like SCOTS's itox
    assert np.array_equal(pts, g.first + idx * g.eta)
    # any point of a cell (half-open) maps back to it
    jitter = (rng.random(pts.shape) - 0.5) * 0.999 * g.eta
    assert np.array_equal(g.points_to_ids(pts + jitter), ids)
    with pytest.raises(GridError):
        g.points_to_ids(np.array([[10.2, 0.0, 0.0]]))
    with pytest.raises(GridError):
        g.ids_to_indices(np.array([g.size]))


def test_cells_may_stick_out_of_bounds() -> None:
    g = UniformGrid((0,), (1,), (0.3,))
    # points 0, 0.3, 0.6, 0.9; the last cell reaches 1.05
    assert g.n[0] == 4
    lo, hi = g.cell_bounds(np.array([0, 3]))
    assert lo[0, 0] == pytest.approx(-0.15) and hi[1, 0] == pytest.approx(1.05)
    assert g.contains(np.array([[1.04]])).all() and not g.contains(np.array([[1.06]])).any()


def test_periodic_dimension_tiles_the_period() -> None:
    g = UniformGrid((0, -np.pi), (1, np.pi), (0.5, 2 * np.pi / 8), periodic=(1,))
    assert tuple(g.n) == (3, 8)
    c = g.points()[:, 1]
    assert np.allclose(np.unique(np.round(c, 12)), -np.pi + np.arange(8) * np.pi / 4)
    # wrap around: pi maps to the cell of -pi
    a = g.points_to_ids(np.array([[0.0, np.pi]]))
    b = g.points_to_ids(np.array([[0.0, -np.pi]]))
    assert a[0] == b[0]
    assert np.array_equal(
        g.indices_to_ids(np.array([[0, 8]])), g.indices_to_ids(np.array([[0, 0]]))
    )
    assert g.contains(np.array([[0.0, 100.0]])).all()
    w = g.wrap(np.array([[0.0, 3 * np.pi]]))
    assert -np.pi - np.pi / 8 <= w[0, 1] < np.pi - np.pi / 8
    with pytest.raises(GridError, match="tile"):
        UniformGrid((0,), (1,), (0.3,), periodic=(0,))


def test_bad_grids_raise() -> None:
    with pytest.raises(GridError):
        UniformGrid((0, 0), (1,), (0.1, 0.1))
    with pytest.raises(GridError):
        UniformGrid((0,), (1,), (0.0,))
    with pytest.raises(GridError):
        UniformGrid((1,), (0,), (0.1,))
    assert smallest_uint(255) == np.uint8 and smallest_uint(256) == np.uint16
