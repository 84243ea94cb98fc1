"""The box-form abstraction: SCOTS's anchor sample posts, the translation path, periodic wrap."""

from __future__ import annotations

import numpy as np
import pytest

from synthesis.abstraction.errors import AbstractionError
from synthesis.abstraction.grid import UniformGrid
from synthesis.abstraction.growth import closed_form_growth_bound, lipschitz_growth_bound
from synthesis.abstraction.integrate import rk4_post
from synthesis.abstraction.relation import abstract, detect_translation_invariance
from synthesis.examples.scots_vehicle import vehicle_example

# ../shared/anchors/scots_vehicle.md, "Sample posts"
ANCHOR = [
    (
        (5, 5, 0),
        (0.9, 0.3),
        (5.26794328502918, 5.05298061251836, 0.0835207873945983),
        0.127321041455423,
        ((26, 25, 17), (27, 26, 18)),
        8,
    ),
    (
        (5, 5, 0),
        (-0.6, -0.9),
        (4.808731834995, 5.09211700576073, 0.226828479159061),
        0.121275053429453,
        ((23, 25, 18), (25, 26, 19)),
        12,
    ),
    ((9.2, 0.2, 0), (0, 0), (9.2, 0.2, 0.0), 0.1 + 2e-11, ((45, 0, 16), (47, 2, 18)), 27),
    (
        (0.2, 0.2, 3.4),
        (0.9, -0.9),
        (-0.0825806089322686, 0.344950983566749, 3.05975728126141),
        0.13191258013418,
        None,
        0,
    ),
    ((10, 5, 0), (0.9, 0), (10.27, 5, 0), 0.1270000000254, None, 0),
]


def _ids(grid: UniformGrid, pt: tuple[float, ...]) -> int:
    return int(grid.points_to_ids(np.array([pt], dtype=float))[0])


@pytest.mark.parametrize("rhs", ["compiled", "numpy", "plain"])
def test_anchor_sample_posts_reproduced(rhs: str) -> None:
    ex = vehicle_example(rhs=rhs)
    g, ig = ex["state_grid"], ex["input_grid"]
    cells = sorted({_ids(g, row[0]) for row in ANCHOR})
    keep = np.ones(g.size, dtype=bool)
    keep[cells] = False
    a = abstract(g, ig, ex["post"], ex["radius_post"], avoid=keep)
    assert a.meta["integrations"] == len(cells) * 49
    for centre, u, post_c, rad, box, size in ANCHOR:
        cell, inp = _ids(g, centre), _ids(ig, u)
        x = g.ids_to_points(np.array([cell]))
        uu = ig.ids_to_points(np.array([inp]))
        assert np.allclose(x[0], centre, atol=1e-12)
        r0 = np.broadcast_to(g.eta / 2 + g.eta / 1e10, (1, 3)).copy()
        r = ex["radius_post"](r0, x, uu)
        xp = ex["post"](x.copy(), uu)
        assert np.allclose(xp[0], post_c, rtol=0, atol=5e-14)
        assert r[0, 0] == pytest.approx(rad, rel=1e-13, abs=0)
        assert r[0, 1] == pytest.approx(rad, rel=1e-13, abs=0)
        if box is None:
            assert not a.enabled(cell)[inp]
            assert a.box(cell, inp) is None and len(a.successors(cell, inp)) == 0
        else:
            assert a.enabled(cell)[inp]
            lo, hi = a.box(cell, inp)
            assert (tuple(lo), tuple(hi)) == box
            succ = a.successors(cell, inp)
            assert len(succ) == size
            idx = g.ids_to_indices(succ)
            assert np.all((idx >= lo) & (idx <= hi))


def _reduced_vehicle() -> dict:
    return vehicle_example(ub=(2.0, 2.0, 3.5))


def test_reduced_vehicle_translation_path_identical() -> None:
    ex = _reduced_vehicle()
    g = ex["state_grid"]
    assert g.size == 11 * 11 * 35
    args = (g, ex["input_grid"], ex["post"], ex["radius_post"])
    gen = abstract(*args, avoid=ex["avoid"])
    assert detect_translation_invariance(
        g, ex["input_grid"].points(), ex["post"], ex["radius_post"]
    ) == (0, 1)
    fast = abstract(*args, avoid=ex["avoid"], translation="auto")
    assert fast.meta["translation_dims"] == (0, 1)
    assert fast.meta["integrations"] == 35 * 49
    assert np.array_equal(gen.code != 0, fast.code != 0)
    en = gen.code != 0
    assert np.array_equal(gen.lo[:, en], fast.lo[:, en])
    assert np.array_equal(gen.extents[gen.code[en]], fast.extents[fast.code[en]])
    assert gen.n_transitions == fast.n_transitions > 0
    assert gen.post_size_histogram() == fast.post_size_histogram()
    # the plain (cos, sin) and half-angle (tan) right-hand sides agree too, and the numba loops
    # compute the numpy half-angle formula bit for bit
    for rhs in ("plain", "numpy"):
        other = vehicle_example(rhs=rhs, ub=(2.0, 2.0, 3.5))
        go = abstract(
            g, other["input_grid"], other["post"], other["radius_post"], avoid=ex["avoid"]
        )
        assert np.array_equal(go.code != 0, en) and np.array_equal(go.lo[:, en], gen.lo[:, en])
    numpy_post = vehicle_example(rhs="numpy")["post"]
    rng = np.random.default_rng(3)
    x = rng.uniform((0, 0, -3.5), (10, 10, 3.5), size=(500, 3))
    u = rng.uniform(-1, 1, size=(500, 2))
    assert np.array_equal(ex["post"](x, u), numpy_post(x, u))


def test_box_storage_counts_and_expansion_agree() -> None:
    ex = _reduced_vehicle()
    a = abstract(
        ex["state_grid"],
        ex["input_grid"],
        ex["post"],
        ex["radius_post"],
        avoid=ex["avoid"],
        translation=(0, 1),
    )
    assert a.lo.dtype == np.uint8 and a.code.dtype == np.uint8
    assert a.nbytes < 5 * a.n_pairs
    hist = a.post_size_histogram()
    assert sum(k * v for k, v in hist.items()) == a.n_transitions
    ptr, idx = a.expand()
    assert ptr[-1] == a.n_transitions == len(idx)
    rng = np.random.default_rng(1)
    for p in rng.integers(0, a.n_pairs, 300):
        c, u = divmod(int(p), a.n_inputs)
        assert np.array_equal(idx[ptr[p] : ptr[p + 1]], a.successors(c, u))
        assert (ptr[p + 1] > ptr[p]) == a.enabled(c)[u]
    # avoided cells enable nothing
    av = np.flatnonzero(a.avoided)
    assert len(av) and not a.enabled_mask()[av].any()


def test_periodic_successors_wrap_and_never_leave_domain() -> None:
    g = UniformGrid((0.0, 0.0), (1.0, 2 * np.pi), (0.25, 2 * np.pi / 8), periodic=(1,))
    inputs = np.array([[0.0, 0.0], [0.0, 2.0], [0.0, 40.0]])

    def rhs(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.array(u, dtype=float, copy=True)

    post = rk4_post(rhs, 0.5, 2)
    a = abstract(g, inputs, post, closed_form_growth_bound(lambda r, x, u: r + 20.0 * (u > 10)))
    last = g.n[1] - 1
    cell = int(g.indices_to_ids(np.array([[2, last]]))[0])
    # moving +1 rad from the last heading cell wraps to the first ones
    succ_idx = g.ids_to_indices(a.successors(cell, 1))
    assert set(succ_idx[:, 1]) <= {0, 1, 7} and 0 in set(succ_idx[:, 1])
    lo, hi = a.box(cell, 1)
    assert 0 <= lo[1] < g.n[1]
    # standing still: the box straddles the seam, reported with hi past n - 1
    lo, hi = a.box(cell, 0)
    assert (lo[1], hi[1]) == (last - 1, last + 1)
    assert set(g.ids_to_indices(a.successors(cell, 0))[:, 1]) == {last - 1, last, 0}
    # a spread beyond the period covers every heading cell once
    s = g.ids_to_indices(a.successors(cell, 2))
    assert sorted(set(s[:, 1])) == list(range(8))
    assert len(a.successors(cell, 2)) == len(set(a.successors(cell, 2)))
    # (SCOTS's rule: the outermost cells always reach past the grid in the non-periodic dim)
    inner = g.ids_to_indices(np.arange(g.size))[:, 0]
    inner = (inner > 0) & (inner < g.n[0] - 1)
    assert a.enabled_mask()[inner, 2].all() and not a.enabled_mask()[~inner].any()


def test_lipschitz_growth_bound_matches_closed_form() -> None:
    a, w, tau = 0.7, 0.05, 0.4
    gb = lipschitz_growth_bound(
        lambda u: np.tile(np.array([[[a, -0.0], [0.0, 0.0]]]), (len(u), 1, 1)), (w, w), tau, 20
    )
    r = np.array([[0.1, 0.1]])
    out = gb(r, r, np.zeros((1, 1)))
    expect0 = np.exp(a * tau) * 0.1 + w * (np.exp(a * tau) - 1) / a
    assert out[0, 0] == pytest.approx(expect0, rel=1e-8)
    assert out[0, 1] == pytest.approx(0.1 + w * tau, rel=1e-12)
    # coupling: off-diagonal entries are taken by absolute value
    gb2 = lipschitz_growth_bound(
        lambda u: np.tile(np.array([[[0.0, -1.0], [0.0, 0.0]]]), (len(u), 1, 1)), (0, 0), 1.0, 10
    )
    assert gb2(np.array([[0.0, 1.0]]), None, np.zeros((1, 1)))[0, 0] == pytest.approx(1.0)


def test_bad_arguments_raise() -> None:
    g = UniformGrid((0.0,), (1.0,), (0.5,))
    post = rk4_post(lambda x, u: u.copy(), 0.1, 1)
    with pytest.raises(AbstractionError):
        abstract(g, np.zeros((0, 1)), post, lambda r, x, u: r)
    with pytest.raises(AbstractionError):
        abstract(g, np.zeros((1, 1)), post, lambda r, x, u: r, measurement_error=(1.0, 2.0))
    with pytest.raises(AbstractionError):
        abstract(g, np.zeros((1, 1)), lambda x, u: x[:, :0], lambda r, x, u: r)
    a = abstract(g, np.zeros((1, 1)), post, lambda r, x, u: r, progress=True)
    with pytest.raises(AbstractionError):
        a.successors(99, 0)
    with pytest.raises(ValueError):
        rk4_post(lambda x, u: x, 0.1, 0)


def test_translation_detection_rejects_state_dependent_dynamics() -> None:
    g = UniformGrid((0.0, 0.0), (2.0, 2.0), (0.25, 0.25))
    inputs = np.array([[0.5, 0.0], [0.0, 0.5]])
    contracting = rk4_post(lambda x, u: u - 0.3 * x, 0.5, 4)
    growth = lipschitz_growth_bound(lambda u: np.zeros((len(u), 2, 2)), (0.0, 0.0), 0.5, 4)
    assert detect_translation_invariance(g, inputs, contracting, growth) == ()
    drift = rk4_post(lambda x, u: u + 0.0 * x, 0.5, 4)
    assert detect_translation_invariance(g, inputs, drift, growth) == (0, 1)
    a = abstract(g, inputs, drift, growth, translation="auto")
    b = abstract(g, inputs, drift, growth)
    assert np.array_equal(a.code != 0, b.code != 0) and a.n_transitions == b.n_transitions


def test_a_domain_wider_than_the_grid_is_narrowed_to_it() -> None:
    g = UniformGrid((0.0,), (1.0,), (0.25,))
    post = rk4_post(lambda x, u: np.broadcast_to(u, x.shape).copy(), 1.0, 1)
    wide = abstract(g, np.array([[0.3]]), post, lambda r, x, u: r, domain=((-5.0,), (5.0,)))
    plain = abstract(g, np.array([[0.3]]), post, lambda r, x, u: r)
    assert np.array_equal(wide.code != 0, plain.code != 0)
    assert (wide.code != 0).any() and not (wide.code != 0).all()
    for cell in np.flatnonzero(wide.code != 0):
        assert wide.successors(int(cell), 0).max() < g.size
