"""SCOTS-style grid abstraction with successor sets stored as boxes of cells.

:func:`abstract` computes, for every (cell, input) pair, the box of cells that over-approximates
the states reachable in one sampling period from the cell: ``post`` integrates the cell centre,
``radius_post`` bounds the spread (called with the centre *before* integration), the measurement
error ``z`` (default ``eta / 1e10``) pads the start radius and the result, exactly as SCOTS v0.2
does. A pair whose box leaves the grid (in a non-periodic dimension) is out of domain: the input is
not enabled in the cell. In a periodic dimension the box wraps around.

The result, :class:`Abstraction`, keeps per pair only the lower corner of the box (smallest
unsigned dtype per dimension) and a small code into a table of distinct box extents (code 0:
not enabled), a few bytes per pair instead of SCOTS's 7.2 bytes per transition. Successor sets are
expanded to explicit lists (CSR) only on request.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from synthesis.abstraction.boxes import ExtentCodes, box_offsets, box_params, successor_boxes
from synthesis.abstraction.errors import AbstractionError
from synthesis.abstraction.grid import UniformGrid, smallest_uint
from synthesis.finite_system import FiniteSystem

Array = np.ndarray
PostMap = Callable[[Array, Array], Array]
GrowthBound = Callable[[Array, Array, Array], Array]
Predicate = Callable[[Array], Array]


@dataclass
class Abstraction:
    """The abstract transition relation in box form.

    Pair ``p = cell * n_inputs + input``; its successors are the cells with per-dimension indices
    ``lo[d, p] + k`` (modulo ``n[d]`` in periodic dimensions), ``0 <= k < extents[code[p], d]``.
    ``lo`` is (dim, n_pairs) in the smallest unsigned dtype, ``code`` (n_pairs,) uint8 (wider only
    when there are more distinct extents); ``code[p] == 0`` means the input is not enabled in the
    cell (out of domain or avoided).
    """

    state_grid: UniformGrid
    inputs: Array
    lo: Array
    code: Array
    extents: Array
    avoided: Array | None = None
    meta: dict[str, object] = field(default_factory=dict)

    @property
    def n_cells(self) -> int:
        return self.state_grid.size

    @property
    def n_inputs(self) -> int:
        return int(len(self.inputs))

    @property
    def n_pairs(self) -> int:
        return self.n_cells * self.n_inputs

    @property
    def volumes(self) -> Array:
        """Number of cells of each extent code (code 0: 0)."""
        return np.prod(self.extents, axis=1)

    def code_counts(self) -> Array:
        """Number of pairs per extent code (counted in slices: no int64 copy of ``code``)."""
        counts = np.zeros(len(self.extents), dtype=np.int64)
        step = 1 << 18
        for s in range(0, len(self.code), step):
            counts += np.bincount(self.code[s : s + step], minlength=len(self.extents))
        return counts

    @property
    def n_transitions(self) -> int:
        return int(np.dot(self.code_counts(), self.volumes))

    @property
    def nbytes(self) -> int:
        """Bytes held by the relation (corners, codes, extent table)."""
        return int(self.lo.nbytes + self.code.nbytes + self.extents.nbytes)

    def _pair(self, cell: int, inp: int) -> int:
        if not (0 <= cell < self.n_cells and 0 <= inp < self.n_inputs):
            raise AbstractionError(
                f"(cell, input) = ({cell}, {inp}) out of range "
                f"({self.n_cells} cells, {self.n_inputs} inputs)"
            )
        return cell * self.n_inputs + inp

    def box(self, cell: int, inp: int) -> tuple[Array, Array] | None:
        """Per-dimension index box ``(lo, hi)`` (inclusive, ``hi`` may pass ``n - 1`` in periodic
        dimensions, meaning wrap-around) of the successors, or ``None`` when not enabled."""
        p = self._pair(cell, inp)
        c = int(self.code[p])
        if c == 0:
            return None
        lo = self.lo[:, p].astype(np.int64)
        return lo, lo + self.extents[c] - 1

    def successors(self, cell: int, inp: int) -> Array:
        """Sorted cell ids of the successors of ``(cell, inp)`` (empty when not enabled)."""
        p = self._pair(cell, inp)
        c = int(self.code[p])
        if c == 0:
            return np.zeros(0, dtype=np.int64)
        offs = box_offsets(self.extents[c])
        idx = self.lo[:, p].astype(np.int64) + offs
        g = self.state_grid
        idx = np.where(g.period_mask, idx % g.n, idx)
        return np.sort(idx @ g.strides)

    def enabled(self, cell: int) -> Array:
        """Bool mask over inputs enabled in ``cell``."""
        p = self._pair(cell, 0)
        return self.code[p : p + self.n_inputs] != 0

    def enabled_mask(self) -> Array:
        """(n_cells, n_inputs) bool: which inputs are enabled where."""
        return (self.code != 0).reshape(self.n_cells, self.n_inputs)

    def post_size_histogram(self) -> dict[int, int]:
        """``{successor-set size: number of enabled pairs}``."""
        counts = self.code_counts()
        hist: dict[int, int] = {}
        for k in range(1, len(self.extents)):
            if counts[k]:
                v = int(self.volumes[k])
                hist[v] = hist.get(v, 0) + int(counts[k])
        return dict(sorted(hist.items()))

    def expand(self, *, chunk: int = 1 << 16) -> tuple[Array, Array]:
        """Explicit successor lists in CSR form ``(ptr int64, idx int32)`` over pairs, sorted."""
        g = self.state_grid
        sizes = self.volumes[self.code]
        ptr = np.zeros(self.n_pairs + 1, dtype=np.int64)
        np.cumsum(sizes, out=ptr[1:])
        idx = np.empty(int(ptr[-1]), dtype=np.int32 if g.size < 2**31 else np.int64)
        wraps = bool(g.periodic)
        for k in range(1, len(self.extents)):
            rows_all = np.flatnonzero(self.code == k)
            if len(rows_all) == 0:
                continue
            offs = box_offsets(self.extents[k])  # (V, n)
            v = len(offs)
            step = max(1, chunk // v)
            for s in range(0, len(rows_all), step):
                rows = rows_all[s : s + step]
                cidx = self.lo[:, rows].T.astype(np.int64)[:, None, :] + offs[None, :, :]
                if wraps:
                    cidx = np.where(g.period_mask, cidx % g.n, cidx)
                flat = cidx @ g.strides
                if wraps:
                    flat.sort(axis=1)
                idx[ptr[rows][:, None] + np.arange(v)] = flat
        return ptr, idx

    def to_finite_system(
        self,
        observations: Array,
        propositions: Sequence[str],
        pred_may: Array,
        pred_must: Array,
        initial: Array,
        **kwargs: object,
    ) -> FiniteSystem:
        """Expand to a :class:`synthesis.finite_system.FiniteSystem` with the given maps."""
        ptr, idx = self.expand()
        sys = FiniteSystem(
            n_states=self.n_cells,
            n_inputs=self.n_inputs,
            succ_ptr=ptr,
            succ_idx=idx.astype(np.int32, copy=False),
            observations=np.asarray(observations, dtype=bool),
            propositions=tuple(propositions),
            pred_may=np.asarray(pred_may, dtype=bool),
            pred_must=np.asarray(pred_must, dtype=bool),
            initial=np.asarray(initial, dtype=np.int64),
            **kwargs,  # type: ignore[arg-type]
        )
        return sys


def _input_points(input_grid: UniformGrid | Array) -> Array:
    if isinstance(input_grid, UniformGrid):
        return input_grid.points()
    u = np.asarray(input_grid, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    if u.ndim != 2 or len(u) == 0:
        raise AbstractionError(f"inputs must be a UniformGrid or an (M, m) array, got {u.shape}")
    return u


def detect_translation_invariance(
    grid: UniformGrid,
    inputs: Array,
    post: PostMap,
    radius_post: GrowthBound,
    *,
    samples: int = 64,
    rtol: float = 1e-9,
    seed: int = 0,
) -> tuple[int, ...]:
    """Dimensions along which ``post`` commutes with grid shifts and ``radius_post`` is constant.

    Probes ``samples`` random (cell, input) pairs per dimension with random grid shifts; a
    heuristic (the dynamics are only sampled), so :func:`abstract` offers it as an opt-in path.
    """
    rng = np.random.default_rng(seed)
    dims = []
    r0 = np.broadcast_to(grid.eta / 2, (samples, grid.dim)).copy()
    for d in range(grid.dim):
        if grid.n[d] < 2:
            continue
        idx = rng.integers(0, grid.n, size=(samples, grid.dim))
        shift = rng.integers(1, grid.n[d], size=samples)
        idx2 = idx.copy()
        idx2[:, d] = (idx[:, d] + shift) % grid.n[d]
        x1 = grid.indices_to_points(idx)
        x2 = grid.indices_to_points(idx2)
        u = inputs[rng.integers(0, len(inputs), size=samples)]
        p1 = np.asarray(post(x1.copy(), u), dtype=float)
        p2 = np.asarray(post(x2.copy(), u), dtype=float)
        q1 = np.asarray(radius_post(r0.copy(), x1.copy(), u), dtype=float)
        q2 = np.asarray(radius_post(r0.copy(), x2.copy(), u), dtype=float)
        scale = 1.0 + np.abs(x1) + np.abs(x2)
        same_post = np.all(np.abs((p2 - x2) - (p1 - x1)) <= rtol * scale)
        same_r = np.all(np.abs(q2 - q1) <= rtol * (1.0 + np.abs(q1)))
        if same_post and same_r:
            dims.append(d)
    return tuple(dims)


def abstract(
    state_grid: UniformGrid,
    input_grid: UniformGrid | Array,
    post: PostMap,
    radius_post: GrowthBound,
    *,
    avoid: Predicate | Array | None = None,
    measurement_error: Sequence[float] | Array | None = None,
    translation: str | Sequence[int] | None = None,
    domain: tuple[Sequence[float], Sequence[float]] | None = None,
    cell_radius: Sequence[float] | Array | None = None,
    chunk_pairs: int = 8192,
    progress: bool = False,
) -> Abstraction:
    """The SCOTS v0.2 abstraction of ``post`` / ``radius_post`` over ``state_grid``.

    - ``input_grid``: a :class:`UniformGrid` (its points in id order) or an explicit (M, m) array.
    - ``post(x, u)`` and ``radius_post(r, x, u)``: vectorised, one row per (cell, input) pair;
      ``radius_post`` gets the centre before integration and is called first.
    - ``avoid``: predicate on cell centres (or a bool mask over cells); avoided cells are never
      integrated and enable no input, but may still be successors.
    - ``measurement_error``: ``z`` per dimension, default ``eta / 1e10``.
    - ``translation``: ``None`` (general path), ``"auto"`` (probe for translation invariance,
      :func:`detect_translation_invariance`) or the dimensions along which the dynamics are
      asserted translation invariant; then only one cell per orbit is integrated and the others
      are shifted copies (the boxes are computed the same way as on the general path).
    - ``domain``: ``(lo, hi)`` replacing SCOTS's out-of-domain bounds ``first - eta/2`` and
      ``last + eta/2`` (non-periodic dimensions; ``nan`` entries keep SCOTS's bound). A pair is out
      of domain when ``left <= lo`` or ``right >= hi`` in some dimension; bounds wider than
      SCOTS's are narrowed to them (successor boxes never leave the grid).
    - ``cell_radius``: the start radius per dimension before padding, default ``eta / 2`` (the
      whole cell, as SCOTS). A smaller entry is only sound when the states that matter lie within
      that radius of a cell centre in that dimension (a lattice dimension, see
      :attr:`synthesis.problem.ControlProblem.lattice_dims`).
    """
    t_wall = time.perf_counter()
    t_cpu = time.process_time()
    g = state_grid
    inputs = _input_points(input_grid)
    m_inputs = len(inputs)
    z = g.eta / 1e10 if measurement_error is None else np.asarray(measurement_error, dtype=float)
    if z.shape != (g.dim,) or np.any(z < 0):
        raise AbstractionError(f"measurement_error must be {g.dim} non-negative numbers, got {z}")
    r_cell = g.eta / 2 if cell_radius is None else np.asarray(cell_radius, dtype=float)
    if r_cell.shape != (g.dim,) or np.any(r_cell < 0) or np.any(r_cell > g.eta / 2):
        raise AbstractionError(f"cell_radius must be {g.dim} numbers in [0, eta/2], got {r_cell}")
    r_start = r_cell + z
    dom_lo = g.first - g.eta / 2
    dom_hi = g.last + g.eta / 2
    if domain is not None:
        dlo = np.asarray(domain[0], dtype=float)
        dhi = np.asarray(domain[1], dtype=float)
        if dlo.shape != (g.dim,) or dhi.shape != (g.dim,):
            raise AbstractionError(f"domain bounds must have {g.dim} entries each")
        # never wider than the grid: a box must not reach past its first or last cell
        dom_lo = np.where(np.isnan(dlo), dom_lo, np.maximum(dlo, dom_lo))
        dom_hi = np.where(np.isnan(dhi), dom_hi, np.minimum(dhi, dom_hi))

    avoided: Array | None = None
    if avoid is not None:
        if callable(avoid):
            avoided = np.zeros(g.size, dtype=bool)
            step = 1 << 16
            for s in range(0, g.size, step):
                ids = np.arange(s, min(g.size, s + step))
                avoided[ids] = np.asarray(avoid(g.ids_to_points(ids)), dtype=bool)
        else:
            avoided = np.asarray(avoid, dtype=bool)
            if avoided.shape != (g.size,):
                raise AbstractionError(f"avoid mask has shape {avoided.shape}, need ({g.size},)")

    tdims: tuple[int, ...] = ()
    if translation == "auto":
        tdims = detect_translation_invariance(g, inputs, post, radius_post)
    elif translation is not None:
        tdims = tuple(sorted({int(d) for d in translation}))
        if any(d < 0 or d >= g.dim for d in tdims):
            raise AbstractionError(f"translation dimensions {tdims} out of range")

    n_pairs = g.size * m_inputs
    lo_all = np.zeros((g.dim, n_pairs), dtype=smallest_uint(int(g.n.max()) - 1))
    code_all = np.zeros(n_pairs, dtype=np.uint8)
    codes = ExtentCodes(g)
    params = box_params(g, z, dom_lo, dom_hi)
    inv_mask = np.isin(np.arange(g.dim), tdims)

    # the representatives of the translation path: index 0 in every invariant dimension
    rep_delta = rep_radius = rep_strides = None
    n_integrated = 0
    if tdims:
        sub_n = np.where(inv_mask, 1, g.n)
        rep_strides = np.concatenate([[1], np.cumprod(sub_n)[:-1]]).astype(np.int64)
        n_rep = int(np.prod(sub_n))
        ridx = (np.arange(n_rep)[:, None] // rep_strides) % sub_n
        xr = np.repeat(g.indices_to_points(ridx), m_inputs, axis=0)
        ur = np.tile(inputs, (n_rep, 1))
        rep_radius = np.ascontiguousarray(
            np.asarray(
                radius_post(np.broadcast_to(r_start, xr.shape).copy(), xr.copy(), ur), dtype=float
            ).T
        )
        rep_delta = np.ascontiguousarray((np.asarray(post(xr.copy(), ur), dtype=float) - xr).T)
        n_integrated = len(xr)

    cells_per_chunk = max(1, chunk_pairs // m_inputs)
    u_block = np.tile(np.ascontiguousarray(inputs.T), cells_per_chunk)  # (m, cells * M)
    rank = np.arange(m_inputs)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=g.size, desc="abstraction", unit="cell", unit_scale=True)
    for s in range(0, g.size, cells_per_chunk):
        e = min(g.size, s + cells_per_chunk)
        ids = np.arange(s, e)
        whole = True
        if avoided is not None:
            keep = ~avoided[s:e]
            if not keep.all():
                ids = ids[keep]
                whole = False
        k = len(ids)
        if k:
            n_rows = k * m_inputs
            cidx = (ids[:, None] // g.strides) % g.n
            xc = g.indices_to_points(cidx)  # (k, dim)
            xt = np.repeat(np.ascontiguousarray(xc.T), m_inputs, axis=1)  # (dim, rows)
            if tdims:
                rid = np.where(inv_mask, 0, cidx) @ rep_strides
                rrows = (rid[:, None] * m_inputs + rank).ravel()
                xt += np.take(rep_delta, rrows, axis=1)
                xp = xt.T
                rp = np.take(rep_radius, rrows, axis=1).T
            else:
                u = u_block[:, :n_rows].T
                r0 = np.repeat(r_start[:, None], n_rows, axis=1).T
                rp = np.asarray(radius_post(r0, xt.T, u), dtype=float)
                xp = np.asarray(post(xt.T, u), dtype=float)
                n_integrated += n_rows
            if xp.shape != (n_rows, g.dim) or rp.shape != xp.shape:
                raise AbstractionError(
                    f"post/radius_post returned shapes {xp.shape}/{rp.shape}, "
                    f"expected {(n_rows, g.dim)}"
                )
            ok, lo, ext = successor_boxes(
                np.ascontiguousarray(xp.T, dtype=np.float64),
                np.ascontiguousarray(rp.T, dtype=np.float64),
                params,
            )
            c = codes.encode(ext)  # 0 where not ok
            if len(codes.extents) > np.iinfo(code_all.dtype).max:
                code_all = code_all.astype(np.uint32 if len(codes.extents) > 65535 else np.uint16)
            p0, p1 = s * m_inputs, e * m_inputs
            if whole:
                lo_all[:, p0:p1] = lo
                code_all[p0:p1] = c
            else:
                rows_kept = np.repeat(keep, m_inputs)
                for d in range(g.dim):  # boolean masks on contiguous slices: the fast scatter
                    lo_all[d, p0:p1][rows_kept] = lo[d]
                code_all[p0:p1][rows_kept] = c
        if bar is not None:
            bar.update(e - s)
    if bar is not None:
        bar.close()
    ext_table = np.asarray(codes.extents, dtype=np.int64)
    meta: dict[str, object] = {
        "cpu_seconds": time.process_time() - t_cpu,
        "wall_seconds": time.perf_counter() - t_wall,
        "integrations": n_integrated,
        "translation_dims": tdims,
        "avoided_cells": int(avoided.sum()) if avoided is not None else 0,
    }
    return Abstraction(g, inputs, lo_all, code_all, ext_table, avoided, meta)
