"""SCOTS's box arithmetic: the box of cells that over-approximates a successor set.

A successor box is stored as its lower corner and a small code into a table of distinct box
extents (:class:`ExtentCodes`); :func:`successor_boxes` turns integrated centres and radii into
boxes (compiled loop when built, numpy otherwise, the same bits), wrapping periodic dimensions.
"""

from __future__ import annotations

import numpy as np

from synthesis.abstraction.errors import AbstractionError
from synthesis.abstraction.grid import UniformGrid
from synthesis.abstraction.integrate import compiled_kernels

Array = np.ndarray


_TABLE_LIMIT = 1 << 20  # dense extent->code lookup up to this many possible extents


def box_offsets(ext: Array) -> Array:
    """All offsets of a box of extent ``ext`` (V, n), dimension 0 fastest (ascending ids)."""
    ext = np.asarray(ext, dtype=np.int64)
    n = len(ext)
    grids = np.indices(tuple(int(e) for e in ext[::-1])).reshape(n, -1)
    return grids[::-1].T.copy()


class ExtentCodes:
    """Assigns small integer codes to distinct extent vectors (code 0 reserved: disabled)."""

    def __init__(self, grid: UniformGrid) -> None:
        self.base = grid.n + 1
        self.mult = np.concatenate([[1], np.cumprod(self.base)[:-1]]).astype(np.int64)
        space = int(np.prod(self.base.astype(object)))
        self.table = np.zeros(space, dtype=np.int32) if space <= _TABLE_LIMIT else None
        self.keys: dict[int, int] = {0: 0}  # key 0: the zero extent of a disabled pair
        self.extents: list[Array] = [np.zeros(grid.dim, dtype=np.int64)]

    def encode(self, ext: Array) -> Array:
        """Codes of the extents ``ext`` (dim, N); an all-zero extent (disabled) gets code 0."""
        key = ext[0] * self.mult[0]
        for d in range(1, len(self.mult)):
            key += ext[d] * self.mult[d]
        ext = ext.T
        if self.table is not None:
            codes = self.table[key]
            new = codes == 0
            if not new.any():
                return codes
            new &= key != 0
            for kk in np.unique(key[new]):
                self._add(int(kk), ext[np.flatnonzero(key == kk)[0]])
            return self.table[key]
        uniq, inv = np.unique(key, return_inverse=True)
        lut = np.empty(len(uniq), dtype=np.int32)
        for j, kk in enumerate(uniq):
            kk = int(kk)
            if kk not in self.keys:
                self._add(kk, ext[np.flatnonzero(key == kk)[0]])
            lut[j] = self.keys[kk]
        return lut[inv]

    def _add(self, key: int, ext: Array) -> None:
        code = len(self.extents)
        self.keys[key] = code
        self.extents.append(np.asarray(ext, dtype=np.int64).copy())
        if self.table is not None:
            self.table[key] = code


_BOX_LIMIT = 2.0**52  # a floor beyond this in a periodic dimension: the box wraps fully


def box_params(grid: UniformGrid, z: Array, dom_lo: Array, dom_hi: Array) -> Array:
    """The (8, dim) parameter rows of the box arithmetic: z, first, eta/2, eta, domain bounds,
    periodic flag, number of cells."""
    return np.ascontiguousarray(
        np.stack(
            [
                z,
                grid.first,
                grid.eta / 2,
                grid.eta,
                dom_lo,
                dom_hi,
                grid.period_mask.astype(float),
                grid.n.astype(float),
            ]
        ),
        dtype=np.float64,
    )


def successor_boxes(
    xp: Array, rp: Array, params: Array, *, compiled: bool | None = None
) -> tuple[Array, Array, Array]:
    """SCOTS's box arithmetic on post centres ``xp`` and radii ``rp`` (both (dim, N) C-contiguous).

    Per dimension ``left = x - r - z`` and ``right = x + r + z``; the row is out of domain when
    ``left <= dom_lo`` or ``right >= dom_hi`` (non-periodic) or either is not finite (periodic).
    Otherwise ``lo = floor((left - first + eta/2) / eta)`` and ``ext = floor(right ...) - lo + 1``;
    in a periodic dimension ``lo`` is taken modulo ``n`` and a box of ``n`` or more cells becomes
    the whole circle. Returns ``ok`` (N,) bool, ``lo`` and ``ext`` (dim, N) int64, zero where
    ``ok`` is false. The compiled loop (``synthesis/_kernels.c``) and the numpy one give the same
    arrays. A box empty in some dimension (a negative radius) raises :class:`AbstractionError`.
    """
    kernels = compiled_kernels(compiled)
    dim, rows = xp.shape
    ok = np.empty(rows, dtype=bool)
    lo = np.empty((dim, rows), dtype=np.int64)
    ext = np.empty((dim, rows), dtype=np.int64)
    if kernels is not None:
        empty = kernels.boxes(xp, rp, params, ok, lo, ext)
    else:
        empty = boxes_numpy(xp, rp, params, ok, lo, ext)
    if empty:
        raise AbstractionError(
            f"radius_post returned a negative radius: {empty} successor boxes are empty"
        )
    return ok, lo, ext


def boxes_numpy(xp: Array, rp: Array, prm: Array, ok: Array, lo: Array, ext: Array) -> int:
    dim, rows = xp.shape
    ok[:] = True
    left = np.empty(rows)
    right = np.empty(rows)
    for d in range(dim):
        z, first, half, eta, dlo, dhi, periodic, n = prm[:, d]
        np.subtract(xp[d], rp[d], out=left)
        left -= z
        np.add(xp[d], rp[d], out=right)
        right += z
        if periodic:
            ok &= np.isfinite(left) & np.isfinite(right)
        else:
            ok &= (left > dlo) & (right < dhi)  # NaN compares false
        left[~ok] = 0.0
        right[~ok] = 0.0
        left -= first
        left += half
        left /= eta
        right -= first
        right += half
        right /= eta
        np.floor(left, out=left)
        np.floor(right, out=right)
        if periodic:
            nd = int(n)
            huge = (left < -_BOX_LIMIT) | (right > _BOX_LIMIT)
            left[huge] = 0.0
            right[huge] = nd
        lo[d] = left
        ext[d] = right
        ext[d] -= lo[d]
        ext[d] += 1
        if periodic:
            full = ext[d] >= nd
            lo[d] %= nd
            lo[d][full] = 0
            ext[d][full] = nd
    bad = ~ok
    lo[:, bad] = 0
    ext[:, bad] = 0
    return int(np.count_nonzero(ok & (ext < 1).any(axis=0)))
