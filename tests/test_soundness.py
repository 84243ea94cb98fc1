"""Soundness of the abstraction by sampling: zero escapes and the eFRR conditions (A1)-(A3).

Concrete states are sampled in cells (boundaries included), disturbances in their bounds (drawn
afresh for every fine integration sub-step, and bang-bang), the true dynamics are integrated finely
and every endpoint must lie in a successor cell of its (cell, input) pair (A2). Sampled start states
must lie in initial cells (A1); the sensor's reading of a sampled state, mapped by gamma, must be
an observation of its cell (A3); its true valuation must lie between the cell's must and may sets.
"""

from __future__ import annotations

import numpy as np
import pytest

from synthesis.abstraction.grid import UniformGrid
from synthesis.abstraction.integrate import rk4_trajectory_end
from synthesis.abstraction.maps import measurement_cells, measurement_grid, tile_observations
from synthesis.abstraction.problem_abstraction import build_problem_abstraction
from synthesis.abstraction.relation import Abstraction, abstract
from synthesis.examples.robots import example_point_robot, example_unicycle
from synthesis.examples.scots_vehicle import true_rhs, vehicle_example
from synthesis.problem import ControlProblem, NoisyPositionSensor, TileSensor

Array = np.ndarray


def _sample_in_cells(
    grid: UniformGrid,
    cells: Array,
    k: int,
    rng: np.random.Generator,
    lattice: tuple[tuple[int, ...], float] = ((), 0.0),
    half_open: bool = False,
) -> Array:
    """``k`` points per cell, uniform in the closed cell, a quarter of them on its corners.

    In the ``lattice`` dimensions (``(dims, tolerance)``) the points stay within the tolerance
    of the cell centre: the states the abstraction of a lattice dimension speaks about.
    ``half_open``: cells are ``[lo, hi)`` (the ``"interior"`` observation convention, where a
    point on an upper edge belongs to the next cell), so only lower corners are sampled.
    """
    c = np.repeat(grid.ids_to_points(cells), k, axis=0)
    off = rng.uniform(-0.5, 0.5, c.shape)
    corner = rng.random(len(c)) < 0.25
    upper = -0.5 if half_open else 0.5
    off[corner] = np.where(rng.random((int(corner.sum()), grid.dim)) < 0.5, -0.5, upper)
    dims, tol = lattice
    for d in dims:
        off[:, d] = rng.uniform(-tol, tol, len(c)) / grid.eta[d]
    return c + off * grid.eta


def _in_successor_box(a: Abstraction, pairs: Array, x_end: Array) -> Array:
    g = a.state_grid
    k = np.floor((x_end - g.first + g.eta / 2) / g.eta).astype(np.int64)
    lo = a.lo[:, pairs].T.astype(np.int64)
    ext = a.extents[a.code[pairs]]
    d = k - lo
    d = np.where(g.period_mask, d % g.n, d)
    return np.all((d >= 0) & (d < ext), axis=1)


def _escapes(
    a: Abstraction,
    rhs,
    tau: float,
    disturbance: Array,
    rng: np.random.Generator,
    n_pairs: int = 400,
    per_pair: int = 8,
    substeps: int = 40,
    lattice: tuple[tuple[int, ...], float] = ((), 0.0),
) -> tuple[int, int]:
    enabled = np.flatnonzero(a.code != 0)
    assert len(enabled) > 0
    pairs = rng.choice(enabled, size=min(n_pairs, len(enabled)), replace=False)
    cells, inp = np.divmod(pairs, a.n_inputs)
    x0 = _sample_in_cells(a.state_grid, cells, per_pair, rng, lattice)
    pr = np.repeat(pairs, per_pair)
    u = a.inputs[np.repeat(inp, per_pair)]
    w_bound = np.asarray(disturbance, dtype=float)
    bang = rng.random(len(x0)) < 0.5  # half: bang-bang disturbance, constant sign per trajectory
    sign = np.where(rng.random(x0.shape) < 0.5, -1.0, 1.0)

    def w(_k: int) -> Array:
        free = rng.uniform(-1.0, 1.0, x0.shape)
        return np.where(bang[:, None], sign, free) * w_bound

    x1 = rk4_trajectory_end(rhs, x0, u, tau, substeps, w)
    ok = _in_successor_box(a, pr, x1)
    # the explicit successor lists agree with the box test on a few
    for j in np.flatnonzero(ok)[:20]:
        c, i = divmod(int(pr[j]), a.n_inputs)
        assert a.state_grid.points_to_ids(x1[j : j + 1])[0] in set(a.successors(c, i))
    return int((~ok).sum()), len(ok)


def test_reduced_vehicle_zero_escapes() -> None:
    ex = vehicle_example(ub=(2.0, 2.0, 3.5))
    a = abstract(
        ex["state_grid"],
        ex["input_grid"],
        ex["post"],
        ex["radius_post"],
        avoid=ex["avoid"],
        translation="auto",
    )
    esc, n = _escapes(
        a,
        true_rhs,
        0.3,
        np.zeros(3),
        np.random.default_rng(0),
        n_pairs=1500,
        per_pair=6,
        substeps=60,
    )
    assert n == 9000 and esc == 0


def _true_valuation(problem: ControlProblem, props: tuple[str, ...], x: Array) -> Array:
    pos = x[:, list(problem.position_dims)]
    out = np.zeros((len(x), len(props)), dtype=bool)
    for i, name in enumerate(props):
        for b in problem.predicates.get(name, ()):
            out[:, i] |= b.contains(pos)
    if problem.outside is not None:
        out[:, props.index(problem.outside)] |= ~problem.arena().contains(pos)
    return out


def _readings(problem: ControlProblem, x: Array, rng: np.random.Generator) -> Array:
    """gamma(H(x)) of sampled states: (N, colours) bool for tiles (the environment's reading
    when it exposes its sensor), measurement cell ids (N,) for the noisy position."""
    sensor = problem.sensor
    pos = x[:, list(problem.position_dims)]
    if isinstance(sensor, TileSensor):
        out = tile_observations(sensor, pos)
        try:
            from abocd_gym.sensors import tile_colour
        except ImportError:  # the environments package is optional here
            return out
        env = np.zeros_like(out)
        env[np.arange(len(pos)), tile_colour(sensor, pos)] = True
        assert np.all(out[env]), "environment sensor reads a colour outside the set semantics"
        return env
    assert isinstance(sensor, NoisyPositionSensor)
    eps = sensor.epsilon
    e = rng.uniform(-eps, eps, pos.shape)
    e[: len(e) // 4] = np.where(rng.random((len(e) // 4, pos.shape[1])) < 0.5, -eps, eps)
    y = np.clip(pos + e, sensor.lb, sensor.ub).astype(np.float32).astype(np.float64)
    ids = measurement_cells(sensor, y)
    try:
        from abocd_gym.sensors import measurement_cell as env_cell
    except ImportError:
        return ids
    # the environment's quantiser agrees with gamma (up to its index offset)
    mg = measurement_grid(sensor)
    k0 = np.floor(np.asarray(sensor.lb) / np.asarray(sensor.eta) + 0.5).astype(np.int64)
    assert np.array_equal((env_cell(sensor, y) - k0) @ mg.strides, ids)
    return ids


def check_problem(problem: ControlProblem, seed: int = 0, n_pairs: int = 600) -> None:
    rng = np.random.default_rng(seed)
    pa = build_problem_abstraction(problem)
    a, g = pa.abstraction, pa.grid
    lattice = (tuple(problem.lattice_dims), float(problem.lattice_tolerance))
    # (A2) zero escapes under the true, disturbed dynamics
    esc, n = _escapes(
        a,
        problem.rhs,
        problem.tau,
        np.asarray(problem.disturbance),
        rng,
        n_pairs=n_pairs,
        per_pair=6,
        substeps=max(40, 4 * problem.integration_steps),
        lattice=lattice,
    )
    assert esc == 0, f"{esc} of {n} sampled trajectories escaped their successor boxes"
    # (A1) sampled start states lie in initial cells
    s = problem.start
    x0 = rng.uniform(s.lo, s.hi, (2000, s.dim))
    corners = rng.random(x0.shape) < 0.5
    x0[:200] = np.where(corners[:200], np.asarray(s.lo), np.asarray(s.hi))
    if s.dim < g.dim:
        pytest.skip("start box does not cover every state dimension")
    assert np.isin(g.points_to_ids(g.wrap(x0)), pa.initial).all()
    # (A3) and the predicate map, on states sampled in random cells
    cells = rng.integers(0, g.size, 1500)
    half_open = pa.meta["observation_boundary"] == "interior"
    x = _sample_in_cells(g, cells, 4, rng, lattice, half_open)
    cell_of = np.repeat(cells, 4)
    if isinstance(problem.sensor, TileSensor):
        r = _readings(problem, x, rng)
        # H^ covers the states, the arena box: a cell sticking out of an arena whose edge is off
        # the grid (the paper* layouts) also holds points that are no states, on no tile
        state = problem.arena().contains(x[:, list(problem.position_dims)])
        assert state.mean() > 0.5  # most sampled points are states: the check still bites
        missing = r & ~pa.observations[cell_of]
        assert not missing[state].any(), "a reading is missing from H^"
    else:
        ids = _readings(problem, x, rng)
        assert np.all(pa.observations[cell_of, ids]), "a measurement cell is missing from H^"
    assert pa.observations.any(axis=1).all()
    val = _true_valuation(problem, pa.propositions, x)
    assert np.all(pa.pred_may[cell_of] | ~val), "a true proposition is not in the may set"
    assert np.all(~pa.pred_must[cell_of] | val), "a must proposition is false somewhere"


@pytest.mark.parametrize(
    "make",
    [example_point_robot, lambda: example_point_robot(noisy=True), example_unicycle],
    ids=["point-tiles", "point-noisy", "unicycle"],
)
def test_example_problems_sound(make) -> None:
    check_problem(make())


def _env_ids() -> list[str]:
    try:
        import gymnasium

        import abocd_gym  # noqa: F401
    except ImportError as err:
        print(f"no environments: {err}")
        return []
    return sorted(i for i in gymnasium.registry if i.startswith("ABoCD-"))


@pytest.mark.parametrize("env_id", _env_ids() or [pytest.param("none", marks=pytest.mark.skip)])
def test_environment_abstractions_sound(env_id: str) -> None:
    import gymnasium

    env = gymnasium.make(env_id)
    problem = env.unwrapped.control_problem
    check_problem(problem, seed=1, n_pairs=800)
    env.close()
