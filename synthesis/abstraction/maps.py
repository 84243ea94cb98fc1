"""The observation map ``H^`` and the predicate map of a cell grid (paper Sec. 4, Thm. 2).

Both are non-deterministic and computed from the closed cell boxes: a cell produces every
observation some point of it can produce (the tile colours it meets, or the measurement cells
within epsilon), and may satisfy every proposition whose region it meets (it must satisfy it
when it lies inside one region box). The measurement quantiser of a noisy position sensor, the
refinement's ``gamma``, lives here too: it is the same grid.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from synthesis.abstraction.errors import ProblemAbstractionError
from synthesis.abstraction.grid import UniformGrid
from synthesis.problem import Box, ControlProblem, NoisyPositionSensor, TileSensor

Array = np.ndarray

# a closed cell must be covered by the coloured tiles with this margin to rule out plain floor
_COVER_SLACK = 1e-9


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
