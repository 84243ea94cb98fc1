"""From a :class:`ControlProblem` to the finite abstract system of the paper (Sec. 4).

The transition relation is the SCOTS-style grid abstraction of :mod:`synthesis.abstraction`: the
nominal post ``x_dot = rhs(x, u)`` integrated with RK4, the disturbance ``|w_i| <= disturbance[i]``
and the cell spread handled by the general Lipschitz growth bound. Leaving the arena (in the
position coordinates) takes a pair out of domain: the input is not enabled there.

The observation map ``H^`` and the predicate map are non-deterministic, computed from the closed
cell boxes (Thm. 2): a cell produces every observation some point of it can produce, and may
satisfy every proposition whose region it meets (it must satisfy it when it lies inside one region
box). Cells sticking out of the arena may satisfy ``problem.outside``. Initial cells are the cells
meeting ``problem.start``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from synthesis.abstraction import Abstraction, abstract
from synthesis.finite_system import FiniteSystem
from synthesis.grid import UniformGrid
from synthesis.growth import lipschitz_growth_bound
from synthesis.integrate import rk4_post
from synthesis.problem import Box, ControlProblem, NoisyPositionSensor, TileSensor

Array = np.ndarray

# a closed cell must be covered by the coloured tiles with this margin to rule out plain floor
_COVER_SLACK = 1e-9


class ProblemAbstractionError(ValueError):
    """A control problem that cannot be abstracted as given."""


@dataclass
class ProblemAbstraction:
    """Everything :func:`abstract_problem` computes, before the CSR expansion."""

    problem: ControlProblem
    grid: UniformGrid
    abstraction: Abstraction
    observations: Array
    observation_names: tuple[str, ...]
    propositions: tuple[str, ...]
    pred_may: Array
    pred_must: Array
    initial: Array
    meta: dict[str, object] = field(default_factory=dict)

    def to_finite_system(self) -> FiniteSystem:
        t = time.perf_counter()
        sys = self.abstraction.to_finite_system(
            self.observations,
            self.propositions,
            self.pred_may,
            self.pred_must,
            self.initial,
            input_names=tuple(self.problem.input_names),
            observation_names=self.observation_names,
            meta=dict(self.meta),
        )
        sys.meta["expand_seconds"] = time.perf_counter() - t
        sys.validate()
        return sys


def problem_grid(
    problem: ControlProblem, eta: float | tuple[float, ...] | None = None
) -> UniformGrid:
    """The state grid of ``problem`` (``eta`` overrides ``problem.eta``), periodic dims wrapping."""
    e = problem.eta if eta is None else eta
    e_t = tuple(float(v) for v in np.broadcast_to(np.asarray(e, dtype=float), (problem.state_dim,)))
    return UniformGrid(problem.state_lb, problem.state_ub, e_t, periodic=problem.periodic)


def _position_subgrid(grid: UniformGrid, dims: tuple[int, ...]) -> tuple[Array, Array, Array]:
    """Closed position boxes (lo, hi) of the position sub-grid and each cell's sub-grid index."""
    n = grid.n[list(dims)]
    sub_strides = np.concatenate([[1], np.cumprod(n)[:-1]]).astype(np.int64)
    k = int(np.prod(n))
    idx = (np.arange(k)[:, None] // sub_strides) % n
    centre = grid.first[list(dims)] + idx * grid.eta[list(dims)]
    half = grid.eta[list(dims)] / 2
    cell_idx = (np.arange(grid.size)[:, None] // grid.strides[list(dims)]) % n
    return centre - half, centre + half, cell_idx @ sub_strides


def _meets(lo: Array, hi: Array, box: Box) -> Array:
    """Closed boxes (lo, hi) (N, d) meet the closed ``box``?"""
    blo = np.asarray(box.lo, dtype=float)[: lo.shape[1]]
    bhi = np.asarray(box.hi, dtype=float)[: lo.shape[1]]
    return np.all((lo <= bhi) & (hi >= blo), axis=1)


def _overlaps(lo: Array, hi: Array, box: Box) -> Array:
    """Boxes (lo, hi) share interior with ``box``?"""
    blo = np.asarray(box.lo, dtype=float)[: lo.shape[1]]
    bhi = np.asarray(box.hi, dtype=float)[: lo.shape[1]]
    return np.all((lo < bhi) & (hi > blo), axis=1)


def _inside(lo: Array, hi: Array, box: Box) -> Array:
    blo = np.asarray(box.lo, dtype=float)[: lo.shape[1]]
    bhi = np.asarray(box.hi, dtype=float)[: lo.shape[1]]
    return np.all((lo >= blo) & (hi <= bhi), axis=1)


def _covered(lo: Array, hi: Array, boxes: list[Box]) -> Array:
    """Is each 2-D (or d-D) box [lo, hi] inside the union of ``boxes``? Exact, by compression."""
    out = np.zeros(len(lo), dtype=bool)
    if not boxes:
        return out
    blo = np.asarray([b.lo[: lo.shape[1]] for b in boxes], dtype=float)
    bhi = np.asarray([b.hi[: lo.shape[1]] for b in boxes], dtype=float)
    d = lo.shape[1]
    for c in range(len(lo)):
        touching = np.all((blo <= hi[c]) & (bhi >= lo[c]), axis=1)
        if not touching.any():
            continue
        tl, th = blo[touching], bhi[touching]
        if np.any(np.all((tl <= lo[c]) & (th >= hi[c]), axis=1)):
            out[c] = True
            continue
        # elementary cells of the coordinate compression; covered iff every one's centre is
        cuts = []
        for j in range(d):
            v = np.concatenate([[lo[c, j], hi[c, j]], tl[:, j], th[:, j]])
            v = np.unique(np.clip(v, lo[c, j], hi[c, j]))
            cuts.append((v[:-1] + v[1:]) / 2 if len(v) > 1 else v)
        mids = np.stack(np.meshgrid(*cuts, indexing="ij"), axis=-1).reshape(-1, d)
        inside = np.zeros(len(mids), dtype=bool)
        for a, b in zip(tl, th, strict=True):
            inside |= np.all((mids >= a) & (mids <= b), axis=1)
        out[c] = bool(inside.all())
    return out


def _f32_down(v: Array) -> Array:
    """The largest float32 value <= v (as float64)."""
    f = np.asarray(v, dtype=np.float32)
    f = np.where(f.astype(np.float64) > v, np.nextafter(f, np.float32(-np.inf)), f)
    return f.astype(np.float64)


def _f32_up(v: Array) -> Array:
    """The smallest float32 value >= v (as float64)."""
    f = np.asarray(v, dtype=np.float32)
    f = np.where(f.astype(np.float64) < v, np.nextafter(f, np.float32(np.inf)), f)
    return f.astype(np.float64)


def measurement_grid(sensor: NoisyPositionSensor) -> UniformGrid:
    """The measurement grid of the noisy-position sensor: cells of width ``eta`` centred at integer
    multiples of ``eta``, every cell that meets ``[lb, ub]`` (ids: dimension 0 fastest)."""
    eta = np.asarray(sensor.eta, dtype=float)
    k_lo = np.floor(np.asarray(sensor.lb, dtype=float) / eta + 0.5)
    k_hi = np.floor(np.asarray(sensor.ub, dtype=float) / eta + 0.5)
    return UniformGrid(k_lo * eta, k_hi * eta, eta)


def _noisy_sensor(sensor: NoisyPositionSensor | ControlProblem) -> NoisyPositionSensor:
    s = sensor.sensor if isinstance(sensor, ControlProblem) else sensor
    if not isinstance(s, NoisyPositionSensor):
        raise ProblemAbstractionError(f"not a noisy-position sensor: {type(s).__name__}")
    return s


def measurement_cells(sensor: NoisyPositionSensor | ControlProblem, y: Array) -> Array:
    """The relation gamma, vectorised: measurements (N, d) -> measurement cell ids.

    A measurement outside the measurement grid is mapped to the nearest boundary cell.
    Up to a constant offset per coordinate the indices are ``floor(y / eta + 0.5)``.
    ``sensor`` may also be a :class:`ControlProblem` with a noisy-position sensor.
    """
    mg = measurement_grid(_noisy_sensor(sensor))
    y = np.atleast_2d(np.asarray(y, dtype=float))
    return mg.points_to_ids(y[:, : mg.dim], check=False)


def measurement_cell(sensor: NoisyPositionSensor | ControlProblem, y: Array) -> int:
    """gamma of a single measurement ``y`` (the abstract observation id)."""
    return int(measurement_cells(sensor, np.asarray(y, dtype=float).reshape(1, -1))[0])


def measurement_quantizer(problem: ControlProblem) -> Callable[[Array], int]:
    """gamma for a runtime controller: one real measurement -> abstract observation id."""
    mg = measurement_grid(_noisy_sensor(problem))

    def quantize(y: Array) -> int:
        p = np.asarray(y, dtype=float).reshape(1, -1)[:, : mg.dim]
        return int(mg.points_to_ids(p, check=False)[0])

    return quantize


def tile_observations(sensor: TileSensor, points: Array) -> Array:
    """The tile sensor's possible readings at positions (N, >=2): bool (N, n_colours).

    A point reads the colour of every tile that contains it (closed tiles: on a shared edge
    either colour), and plain floor (colour 0) where it is not inside a coloured tile.
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    out = np.zeros((len(p), sensor.n_observations), dtype=bool)
    for box, colour in sensor.tiles:
        out[:, colour] |= box.contains(p)
    coloured = [(b, c) for b, c in sensor.tiles if c != 0]
    in_tile = np.zeros(len(p), dtype=bool)
    for b, _ in coloured:
        in_tile |= b.contains(p)
    out[:, 0] |= ~in_tile
    return out


def observation_map(
    problem: ControlProblem, grid: UniformGrid, *, boundary: str = "closed"
) -> tuple[Array, tuple[str, ...]]:
    """``H^``: bool (n_cells, n_observations) and the observation names.

    ``boundary="closed"`` (sound for every point of the closed cell and the set-valued tile
    sensor): a cell touching a tile only along an edge may read its colour. ``"interior"``
    ignores such measure-zero contacts: a colour counts when the tile overlaps the cell with
    positive area, plain floor when the coloured tiles do not cover the cell (sound for every
    point off the tile edges).
    """
    if boundary not in ("closed", "interior"):
        raise ProblemAbstractionError(f"boundary must be 'closed' or 'interior', got {boundary!r}")
    dims = problem.position_dims
    lo, hi, sub = _position_subgrid(grid, dims)
    sensor = problem.sensor
    if isinstance(sensor, TileSensor):
        k = sensor.n_observations
        h = np.zeros((len(lo), k), dtype=bool)
        coloured = []
        for box, colour in sensor.tiles:
            if not 0 <= colour < k:
                raise ProblemAbstractionError(f"tile colour index {colour} out of range")
            if boundary == "closed":
                h[:, colour] |= _meets(lo, hi, box)
            else:
                h[:, colour] |= _overlaps(lo, hi, box)
            if colour != 0:
                coloured.append(box)
        slack = _COVER_SLACK if boundary == "closed" else 0.0
        h[:, 0] |= ~_covered(lo - slack, hi + slack, coloured)
        names = tuple(sensor.colours)
    elif isinstance(sensor, NoisyPositionSensor):
        mg = measurement_grid(sensor)
        if mg.dim != len(dims):
            raise ProblemAbstractionError(
                f"measurement grid has {mg.dim} dims, the problem {len(dims)} position dims"
            )
        # the environments report measurements in float32: widen the box to float32 values
        # (rounding is monotone, so a float32-rounded measurement stays inside)
        eps = float(sensor.epsilon)
        a = mg.points_to_indices(_f32_down(lo - eps), check=False)
        b = mg.points_to_indices(_f32_up(hi + eps), check=False)
        h = np.zeros((len(lo), mg.size), dtype=bool)
        ext = b - a + 1
        offs_all = np.indices(tuple(int(v) for v in ext.max(axis=0)[::-1])).reshape(mg.dim, -1)
        offs_all = offs_all[::-1].T
        for c in range(len(lo)):
            o = offs_all[np.all(offs_all < ext[c], axis=1)]
            h[c, (a[c] + o) @ mg.strides] = True
        centres = mg.points()
        names = tuple(
            "m" + str(i) + "(" + ",".join(f"{v:g}" for v in centres[i]) + ")"
            for i in range(mg.size)
        )
    else:
        raise ProblemAbstractionError(f"unknown sensor type {type(sensor).__name__}")
    return h[sub], names


def predicate_map(
    problem: ControlProblem, grid: UniformGrid
) -> tuple[tuple[str, ...], Array, Array]:
    """``(propositions, pred_may, pred_must)`` over the cells of ``grid``."""
    props = set(problem.predicates)
    if problem.outside is not None:
        props.add(problem.outside)
    propositions = tuple(sorted(props))
    lo, hi, sub = _position_subgrid(grid, problem.position_dims)
    may = np.zeros((len(lo), len(propositions)), dtype=bool)
    must = np.zeros_like(may)
    for i, name in enumerate(propositions):
        for box in problem.predicates.get(name, ()):
            may[:, i] |= _meets(lo, hi, box)
            must[:, i] |= _inside(lo, hi, box)
    if problem.outside is not None:
        arena = problem.arena()
        i = propositions.index(problem.outside)
        may[:, i] |= ~_inside(lo, hi, arena)
        must[:, i] |= ~_meets(lo, hi, arena)
    return propositions, may[sub], must[sub]


def initial_cells(problem: ControlProblem, grid: UniformGrid) -> Array:
    """Ids of the cells meeting ``problem.start`` (closed, all of its dimensions)."""
    start = problem.start
    mask = np.ones(grid.size, dtype=bool)
    idx = (np.arange(grid.size)[:, None] // grid.strides) % grid.n
    for d in range(min(start.dim, grid.dim)):
        c = grid.first[d] + np.arange(grid.n[d]) * grid.eta[d]
        a, b = start.lo[d], start.hi[d]
        h = grid.eta[d] / 2
        if grid.period_mask[d]:
            per = grid.n[d] * grid.eta[d]
            ok = np.zeros(grid.n[d], dtype=bool)
            for k in (-1, 0, 1):
                ok |= (c - h + k * per <= b) & (c + h + k * per >= a)
            if b - a >= per:
                ok[:] = True
        else:
            ok = (c - h <= b) & (c + h >= a)
        mask &= ok[idx[:, d]]
    return np.flatnonzero(mask)


def lattice_cell_radius(problem: ControlProblem, grid: UniformGrid, post: object) -> Array | None:
    """Start radii for :func:`abstract`: ``lattice_tolerance`` in lattice dims, else ``eta / 2``.

    A lattice dimension must carry no disturbance, the start region must lie within the
    tolerance of cell centres there, and every input must map each lattice value of every cell
    onto a lattice value again (checked on all (cell, input) pairs; ``ProblemAbstractionError``
    names the first dimension, input and cell that leave the lattice).
    """
    dims = tuple(problem.lattice_dims)
    if not dims:
        return None
    tol = float(problem.lattice_tolerance)
    radius = grid.eta / 2
    for d in dims:
        if not 0 <= d < grid.dim:
            raise ProblemAbstractionError(f"lattice dimension {d} out of range")
        if problem.disturbance[d] != 0:
            raise ProblemAbstractionError(
                f"lattice dimension {d} has disturbance bound {problem.disturbance[d]}, not 0"
            )
        if tol <= 0 or tol >= grid.eta[d] / 4:
            raise ProblemAbstractionError(f"lattice_tolerance {tol} must be in (0, eta/4)")
        for bound in (problem.start.lo[d], problem.start.hi[d]):
            off = (bound - grid.first[d]) / grid.eta[d]
            if abs(off - round(off)) * grid.eta[d] > tol:
                raise ProblemAbstractionError(
                    f"start region bound {bound} of lattice dimension {d} is not a cell centre"
                )
        if problem.start.hi[d] - problem.start.lo[d] > 2 * tol:
            raise ProblemAbstractionError(f"start region must fix lattice dimension {d}")
    centres = grid.ids_to_points(np.arange(grid.size))
    inputs = problem.input_array
    for j, u in enumerate(inputs):
        nxt = np.asarray(post(centres.copy(), np.repeat(u[None, :], len(centres), 0)), dtype=float)
        for d in dims:
            off = (nxt[:, d] - grid.first[d]) / grid.eta[d]
            err = np.abs(off - np.round(off)) * grid.eta[d]
            bad = np.flatnonzero(err > tol)
            if len(bad):
                raise ProblemAbstractionError(
                    f"input {j} moves lattice dimension {d} off the lattice by {err[bad[0]]:.3g} "
                    f"in cell {int(bad[0])} (a turn must be a whole number of grid steps)"
                )
    radius = radius.copy()
    radius[list(dims)] = tol
    return radius


def build_problem_abstraction(
    problem: ControlProblem,
    eta: float | tuple[float, ...] | None = None,
    *,
    progress: bool = False,
    chunk_pairs: int = 8192,
    observation_boundary: str | None = None,
) -> ProblemAbstraction:
    """Grid, box-form transition relation, observation and predicate maps, initial cells.

    ``observation_boundary``: see :func:`observation_map`; ``None`` takes the problem's own
    ``extra["observation_boundary"]`` (the convention its sensor follows), else ``"closed"``.
    """
    if observation_boundary is None:
        observation_boundary = str(problem.extra.get("observation_boundary", "closed"))
    t_wall = time.perf_counter()
    t_cpu = time.process_time()
    grid = problem_grid(problem, eta)
    n = problem.state_dim
    if len(problem.disturbance) != n:
        raise ProblemAbstractionError(
            f"disturbance has {len(problem.disturbance)} entries, the state {n}"
        )
    steps = int(problem.integration_steps)
    post = rk4_post(problem.rhs, problem.tau, steps)
    radius = lipschitz_growth_bound(problem.lipschitz, problem.disturbance, problem.tau, steps)
    dom_lo = np.full(n, np.nan)
    dom_hi = np.full(n, np.nan)
    for d in problem.position_dims:
        if d in problem.periodic:
            raise ProblemAbstractionError(f"position dimension {d} cannot be periodic")
        dom_lo[d] = problem.state_lb[d]
        dom_hi[d] = problem.state_ub[d]
    cell_radius = lattice_cell_radius(problem, grid, post)
    abs_ = abstract(
        grid,
        problem.input_array,
        post,
        radius,
        domain=(dom_lo, dom_hi),
        cell_radius=cell_radius,
        chunk_pairs=chunk_pairs,
        progress=progress,
    )
    obs, obs_names = observation_map(problem, grid, boundary=observation_boundary)
    props, may, must = predicate_map(problem, grid)
    init = initial_cells(problem, grid)
    if len(init) == 0:
        raise ProblemAbstractionError(f"no cell meets the start region {problem.start}")
    meta: dict[str, object] = {
        "problem": problem.name,
        "eta": tuple(float(v) for v in grid.eta),
        "grid_cells": tuple(int(v) for v in grid.n),
        "n_transitions": abs_.n_transitions,
        "observation_boundary": observation_boundary,
        "ambiguous_cells": int((obs.sum(axis=1) > 1).sum()),
        "abstraction_cpu_seconds": abs_.meta["cpu_seconds"],
        "abstraction_wall_seconds": abs_.meta["wall_seconds"],
        "cpu_seconds": time.process_time() - t_cpu,
        "wall_seconds": time.perf_counter() - t_wall,
    }
    return ProblemAbstraction(problem, grid, abs_, obs, obs_names, props, may, must, init, meta)


def abstract_problem(
    problem: ControlProblem,
    eta: float | tuple[float, ...] | None = None,
    *,
    progress: bool = False,
    observation_boundary: str | None = None,
) -> FiniteSystem:
    """The finite abstract system ``S^`` (with ``H^`` and the predicate map) of ``problem``."""
    pa = build_problem_abstraction(
        problem, eta, progress=progress, observation_boundary=observation_boundary
    )
    return pa.to_finite_system()


# --- small example problems (tests, demos) ---------------------------------------------------


def example_point_robot(*, noisy: bool = False) -> ControlProblem:
    """A point robot ``x_dot = u + w`` in [0, 4]^2 with 8 directions (tiles or noisy position)."""
    v = 1.0
    dirs = [(np.cos(a), np.sin(a)) for a in np.arange(8) * np.pi / 4]
    inputs = tuple((v * c, v * s) for c, s in dirs) + ((0.0, 0.0),)
    names = tuple(f"d{k * 45}" for k in range(8)) + ("stop",)

    def rhs(x: Array, u: Array) -> Array:
        return np.array(u[:, :2], dtype=float, copy=True)

    def lipschitz(u: Array) -> Array:
        return np.zeros((len(u), 2, 2))

    if noisy:
        sensor: TileSensor | NoisyPositionSensor = NoisyPositionSensor(
            0.15, (0.0, 0.0), (4.0, 4.0), (0.5, 0.5)
        )
    else:
        sensor = TileSensor(
            ("plain", "red", "blue"),
            ((Box((0.0, 0.0), (1.0, 1.0)), 1), (Box((3.0, 3.0), (4.0, 4.0)), 2)),
        )
    return ControlProblem(
        name="example-point" + ("-noisy" if noisy else ""),
        state_lb=(0.0, 0.0),
        state_ub=(4.0, 4.0),
        eta=(0.2, 0.2),
        inputs=inputs,
        input_names=names,
        rhs=rhs,
        lipschitz=lipschitz,
        tau=0.25,
        disturbance=(0.05, 0.05),
        sensor=sensor,
        predicates={
            "obstacle": (Box((1.8, 1.5), (2.2, 2.5)),),
            "pickup": (Box((0.25, 3.25), (0.75, 3.75)),),
            "dropoff": (Box((3.3, 0.3), (3.7, 0.7)),),
        },
        start=Box((1.0, 1.0), (1.3, 1.3)),
        formula="G !obstacle & GF pickup & GF dropoff",
        integration_steps=5,
    )


def example_unicycle() -> ControlProblem:
    """A unicycle ``(v cos th, v sin th, omega + w)`` with a periodic heading and tile colours."""
    inputs = tuple((v, om) for v in (0.0, 0.5) for om in (-1.0, 0.0, 1.0))
    names = tuple(f"v{v}_w{om}" for v, om in inputs)

    def rhs(x: Array, u: Array) -> Array:
        out = np.empty_like(x)
        out[:, 0] = u[:, 0] * np.cos(x[:, 2])
        out[:, 1] = u[:, 0] * np.sin(x[:, 2])
        out[:, 2] = u[:, 1]
        return out

    def lipschitz(u: Array) -> Array:
        L = np.zeros((len(u), 3, 3))
        L[:, 0, 2] = np.abs(u[:, 0])
        L[:, 1, 2] = np.abs(u[:, 0])
        return L

    return ControlProblem(
        name="example-unicycle",
        state_lb=(0.0, 0.0, -np.pi),
        state_ub=(3.0, 3.0, np.pi),
        eta=(0.25, 0.25, 2 * np.pi / 16),
        inputs=inputs,
        input_names=names,
        rhs=rhs,
        lipschitz=lipschitz,
        tau=0.4,
        disturbance=(0.01, 0.01, 0.05),
        sensor=TileSensor(
            ("plain", "green"), ((Box((0.0, 0.0), (1.0, 1.0)), 1), (Box((1.0, 0.0), (2.0, 0.5)), 1))
        ),
        predicates={
            "obstacle": (Box((1.4, 1.4), (1.6, 1.6)),),
            "goal": (Box((2.2, 2.2), (2.8, 2.8)),),
        },
        start=Box((0.4, 0.4, -0.15), (0.6, 0.6, 0.15)),
        formula="G !obstacle & F goal",
        periodic=(2,),
        integration_steps=8,
    )
