"""From a :class:`ControlProblem` to the finite abstract system of the paper (Sec. 4).

The transition relation is the SCOTS-style grid abstraction of
:mod:`synthesis.abstraction.relation`: the nominal post is the problem's exact ``flow`` (the
robot's own step in closed form) or, without one, ``x_dot = rhs(x, u)`` integrated with RK4; the
disturbance ``|w_i| <= disturbance[i]`` and the cell spread are handled by the Lipschitz growth
bound with a validated matrix exponential
(:func:`synthesis.abstraction.growth.validated_growth_bound`). Leaving the arena (in the position
coordinates) takes a pair out of domain: the input is not enabled there.

The observation map ``H^`` and the predicate map are non-deterministic, computed from the closed
cell boxes (Thm. 2): a cell produces every observation some point of it can produce, and may
satisfy every proposition whose region it meets (it must satisfy it when it lies inside one region
box). Cells sticking out of the arena may satisfy ``problem.outside``. Initial cells are the cells
meeting ``problem.start``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from synthesis.abstraction.errors import AbstractionTooLarge, ProblemAbstractionError
from synthesis.abstraction.grid import UniformGrid
from synthesis.abstraction.growth import validated_growth_bound
from synthesis.abstraction.integrate import PostMap, rk4_post
from synthesis.abstraction.maps import observation_map, predicate_map, rounding_edges
from synthesis.abstraction.relation import Abstraction, abstract
from synthesis.finite_system import FiniteSystem
from synthesis.problem import ControlProblem, NoisyPositionSensor

Array = np.ndarray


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


def problem_post(problem: ControlProblem) -> PostMap:
    """The nominal sampled post ``x -> x(tau)``: ``problem.flow`` (exact) when given, else RK4
    of ``problem.rhs`` in ``problem.integration_steps`` steps (``problem.integration``)."""
    tau = float(problem.tau)
    if not (np.isfinite(tau) and tau > 0):
        raise ProblemAbstractionError(f"tau must be a finite positive number, got {tau}")
    flow = problem.flow
    if flow is None:
        return rk4_post(problem.rhs, tau, int(problem.integration_steps))

    def post(x: Array, u: Array) -> Array:
        return np.asarray(flow(np.asarray(x, dtype=float), np.asarray(u, dtype=float), tau))

    return post


def dynamics_key(problem: ControlProblem) -> str:
    """Every parameter of the robot's step that the abstraction was built for, as one line (it
    goes into the digest: the same grid maps for another integration, sampling time, input set,
    disturbance or robot model are another abstraction)."""
    model = problem.extra.get("robot", problem.rhs.__qualname__)
    return (
        f"model={model};integration={problem.integration};tau={float(problem.tau)!r};"
        f"inputs={[[float(c) for c in u] for u in problem.inputs]!r};"
        f"disturbance={[float(v) for v in problem.disturbance]!r};"
        f"lattice={list(problem.lattice_dims)}:{float(problem.lattice_tolerance)!r}"
    )


# bytes per (cell, input) pair while the relation is built and expanded (the box corner, its
# code, the chunk buffers and the CSR successor lists the engines read), and per cell
_BYTES_PER_PAIR = 96
_BYTES_PER_CELL = 64


def _cells_along(lb: float, ub: float, eta: float) -> float:
    return math.floor((ub - lb) / eta) + 2.0


def estimate_abstraction_bytes(
    problem: ControlProblem, eta: float | tuple[float, ...] | None = None
) -> tuple[float, str]:
    """About how many bytes the abstraction of ``problem`` needs, and the sizes behind it (cells,
    inputs, observations), from the bounds alone: nothing is allocated."""
    e = problem.eta if eta is None else eta
    e_t = np.broadcast_to(np.asarray(e, dtype=float), (problem.state_dim,))
    if not np.all(np.isfinite(e_t) & (e_t > 0)):
        raise ProblemAbstractionError(f"eta must be finite and positive, got {e_t.tolist()}")
    cells = 1.0
    for d, (lb, ub, h) in enumerate(zip(problem.state_lb, problem.state_ub, e_t, strict=True)):
        periodic = d in problem.periodic
        cells *= max(1.0, round((ub - lb) / h)) if periodic else _cells_along(lb, ub, float(h))
    sensor = problem.sensor
    if isinstance(sensor, NoisyPositionSensor):
        n_obs = 1.0
        for lb, ub, h in zip(sensor.lb, sensor.ub, sensor.eta, strict=True):
            if not (math.isfinite(h) and h > 0):
                raise ProblemAbstractionError(f"measurement eta must be positive, got {sensor.eta}")
            n_obs *= _cells_along(lb, ub, float(h))
    else:
        n_obs = float(sensor.n_observations)
    pairs = cells * len(problem.inputs)
    need = pairs * _BYTES_PER_PAIR + cells * _BYTES_PER_CELL + cells * n_obs
    what = f"{cells:.3g} cells x {len(problem.inputs)} inputs, {n_obs:.3g} observations"
    return need, what


def check_finite(problem: ControlProblem) -> None:
    """:class:`ProblemAbstractionError` naming the first parameter that is not a finite number."""
    fields: list[tuple[str, object]] = [
        ("state_lb", problem.state_lb),
        ("state_ub", problem.state_ub),
        ("eta", problem.eta),
        ("inputs", problem.inputs),
        ("tau", problem.tau),
        ("disturbance", problem.disturbance),
    ]
    for name, value in fields:
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ProblemAbstractionError(f"{name} must be numbers, got {value!r}") from None
        if not np.all(np.isfinite(arr)):
            raise ProblemAbstractionError(f"{name} must be finite, got {arr.tolist()}")


def check_abstraction_size(
    problem: ControlProblem, eta: float | tuple[float, ...] | None, max_bytes: int | None
) -> None:
    """:class:`AbstractionTooLarge` when the abstraction would need more than ``max_bytes``."""
    if max_bytes is None:
        return
    need, what = estimate_abstraction_bytes(problem, eta)
    if need > max_bytes:
        raise AbstractionTooLarge(
            f"the abstraction would need about {_gib(need)} ({what}), more than the memory "
            f"limit of {_gib(max_bytes)}: coarsen eta (or measurement_eta)",
            int(min(need, 2**62)),
            int(max_bytes),
        )


def _gib(n: float) -> str:
    return f"{n / (1 << 30):.3g} GiB"


def problem_grid(
    problem: ControlProblem, eta: float | tuple[float, ...] | None = None
) -> UniformGrid:
    """The state grid of ``problem`` (``eta`` overrides ``problem.eta``), periodic dims wrapping."""
    e = problem.eta if eta is None else eta
    e_t = tuple(float(v) for v in np.broadcast_to(np.asarray(e, dtype=float), (problem.state_dim,)))
    return UniformGrid(problem.state_lb, problem.state_ub, e_t, periodic=problem.periodic)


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
        else:  # the closed cell, and the floats the grid rounds into it (they may differ by an ulp)
            e = rounding_edges(grid, d)
            f_lo, f_hi = np.minimum(e[:-1], c - h), np.maximum(np.nextafter(e[1:], -np.inf), c + h)
            f_lo[0], f_hi[-1] = c[0] - h, c[-1] + h
            ok = (f_lo <= b) & (f_hi >= a)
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
    max_bytes: int | None = None,
) -> ProblemAbstraction:
    """Grid, box-form transition relation, observation and predicate maps, initial cells.

    ``observation_boundary``: see :func:`observation_map`; ``None`` takes the problem's own
    ``extra["observation_boundary"]`` (the convention its sensor follows), else ``"closed"``.
    ``max_bytes``: refuse (:class:`AbstractionTooLarge`, with the size it would need) before
    building anything when the estimate (:func:`estimate_abstraction_bytes`) exceeds it.
    """
    check_finite(problem)
    check_abstraction_size(problem, eta, max_bytes)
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
    post = problem_post(problem)
    radius = validated_growth_bound(problem.lipschitz, problem.disturbance, problem.tau)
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
    for d in range(min(problem.start.dim, grid.dim)):
        lo_g, hi_g = grid.first[d] - grid.eta[d] / 2, grid.last[d] + grid.eta[d] / 2
        inside = lo_g <= problem.start.lo[d] <= problem.start.hi[d] <= hi_g
        if not grid.period_mask[d] and not inside:
            raise ProblemAbstractionError(
                f"the start region [{problem.start.lo[d]}, {problem.start.hi[d]}] of dimension {d} "
                f"is not inside the grid's cells [{lo_g}, {hi_g}]"
            )
    init = initial_cells(problem, grid)
    if len(init) == 0:
        raise ProblemAbstractionError(f"no cell meets the start region {problem.start}")
    meta: dict[str, object] = {
        "problem": problem.name,
        "dynamics": dynamics_key(problem),
        "integration": problem.integration,
        "eta": tuple(float(v) for v in grid.eta),
        "grid_cells": tuple(int(v) for v in grid.n),
        "grid_periodic": tuple(int(d) for d in np.flatnonzero(grid.period_mask)),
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
    max_bytes: int | None = None,
) -> FiniteSystem:
    """The finite abstract system ``S^`` (with ``H^`` and the predicate map) of ``problem``
    (``max_bytes``: see :func:`build_problem_abstraction`)."""
    pa = build_problem_abstraction(
        problem,
        eta,
        progress=progress,
        observation_boundary=observation_boundary,
        max_bytes=max_bytes,
    )
    return pa.to_finite_system()
