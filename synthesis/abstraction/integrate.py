"""Fixed-step classical Runge-Kutta (RK4) turning a vectorised right-hand side into a post map.

The evaluation order is SCOTS v0.2's: ``k0 = f(x)``, ``k1 = f(x + h/2 k0)``, ``k2 = f(x + h/2 k1)``,
``k3 = f(x + h k2)``, ``x += h/6 (k0 + 2 k1 + 2 k2 + k3)``, repeated ``steps`` times with
``h = tau / steps``. Rows are independent (one row per (cell, input) pair).

The right-hand side is the user's vectorised callable; the stage arithmetic between its calls
runs in small compiled loops (``synthesis/_kernels.c``), one pass over the state per stage, with
the same floating-point operations in the same order as the formula above and as the numpy
fallback (no fused multiply-add), so both give the same bits.
"""

from __future__ import annotations

from collections.abc import Callable
from types import ModuleType

import numpy as np

try:  # the compiled stage loops (setup.py); the numpy ones below compute the same bits
    from synthesis.abstraction import _kernels
except ImportError:  # pragma: no cover - depends on the build
    _kernels = None

Array = np.ndarray
PostMap = Callable[[Array, Array], Array]

COMPILED = _kernels is not None
"""Whether the compiled stage loops are in use (``False``: numpy fallback, same results)."""


def _first_numpy(k0: Array, c: float, x: Array, tmp: Array) -> None:
    np.multiply(k0, c, out=tmp)
    tmp += x


def _second_numpy(k0: Array, k1: Array, c: float, x: Array, acc: Array, tmp: Array) -> None:
    np.multiply(k1, 2.0, out=acc)
    acc += k0
    np.multiply(k1, c, out=tmp)
    tmp += x


def _third_numpy(k2: Array, c: float, x: Array, acc: Array, tmp: Array) -> None:
    acc += k2 * 2.0  # a temporary: k2 may be tmp itself (a right-hand side returning its input)
    np.multiply(k2, c, out=tmp)
    tmp += x


def _last_numpy(k3: Array, h6: float, acc: Array, x: Array) -> None:
    acc += k3
    acc *= h6
    x += acc


def compiled_kernels(compiled: bool | None = None) -> ModuleType | None:
    """``synthesis.abstraction._kernels`` when ``compiled`` asks for it, else ``None`` (numpy).

    ``compiled=None`` takes the compiled loops when they are built; ``True`` insists on them.
    """
    if compiled is None:
        compiled = COMPILED
    if compiled and _kernels is None:
        raise RuntimeError("synthesis.abstraction._kernels is not built (run pip install -e .)")
    return _kernels if compiled else None


def rk4_stages(compiled: bool | None = None) -> tuple[Callable[..., None], ...]:
    """The four stage updates ``(first, second, third, last)`` of :func:`rk4_post`.

    ``first(k0, c, x, tmp)``: ``tmp = x + c k0``; ``second(k0, k1, c, x, acc, tmp)``:
    ``acc = 2 k1 + k0``, ``tmp = x + c k1``; ``third(k2, c, x, acc, tmp)``: ``acc += 2 k2``,
    ``tmp = x + c k2``; ``last(k3, h6, acc, x)``: ``x += h6 (acc + k3)``. All arrays (n, N)
    C-contiguous float64. ``compiled=None`` takes the compiled loops when built.
    """
    k = compiled_kernels(compiled)
    if k is not None:
        return (k.rk4_first, k.rk4_second, k.rk4_third, k.rk4_last)
    return (_first_numpy, _second_numpy, _third_numpy, _last_numpy)


def _stage_rows(k: object, rows: int, n: int) -> Array:
    """The right-hand side's result as an (n, rows) float64 array (a view when possible)."""
    a = np.asarray(k, dtype=np.float64)
    if a.shape == (rows, n):
        return np.ascontiguousarray(a.T)
    if n == 1 and a.shape == (rows,):
        return np.ascontiguousarray(a[None, :])
    raise ValueError(f"the right-hand side returned shape {a.shape}, expected {(rows, n)}")


def rk4_post(
    rhs: Callable[[Array, object], Array],
    tau: float,
    steps: int = 10,
    *,
    prepare: Callable[[Array], object] | None = None,
    compiled: bool | None = None,
) -> PostMap:
    """The sampled post map ``post(x, u)`` of ``x_dot = rhs(x, u)`` over one period ``tau``.

    ``x`` is (N, n), ``u`` is (N, m); the result is a new (N, n) float64 array. The right-hand
    side is handed (N, n) views whose columns are contiguous (column-major); any layout it
    returns works, ``np.empty_like(x)`` is the fast one. When ``prepare`` is given its result is
    handed to ``rhs`` in place of ``u``: input-only terms of the right-hand side (the input is
    constant over the sampling period) are then computed once instead of ``4 * steps`` times.
    ``prepare`` must be a pure, row-wise function of ``u`` (row ``i`` of its result depends on
    row ``i`` of ``u`` only): when a call's ``u`` equals the first rows of the ``u`` last prepared
    (the abstraction hands every chunk the same tiled inputs), those rows of its result are reused.
    ``compiled``: use the compiled stage loops (``None``: when built; the result is the same).
    """
    if steps < 1:
        raise ValueError(f"rk4_post needs steps >= 1, got {steps}")
    if not tau > 0:
        raise ValueError(f"rk4_post needs tau > 0, got {tau}")
    h = tau / steps
    h2 = h / 2
    h6 = h / 6
    first, second, third, last = rk4_stages(compiled)
    # (u, prepare(u)) of the last prepared call when reusable; replaced whole (thread-safe reads)
    cache: list[tuple[Array, Array] | None] = [None]

    def prepared(u: Array) -> object:
        if prepare is None:
            return u
        entry = cache[0]
        if entry is not None:
            prev_u, prev_p = entry
            rows = len(u)
            if (
                prev_u.dtype == u.dtype
                and prev_u.shape[1:] == u.shape[1:]
                and rows <= len(prev_u)
                and np.array_equal(prev_u[:rows], u)
            ):
                return prev_p[:rows]
        p = prepare(u)
        if isinstance(p, np.ndarray) and p.ndim >= 1 and len(p) == len(u):
            if p.ndim == 2:
                p = np.asfortranarray(p)
            cache[0] = (np.array(u, copy=True), p)
        else:
            cache[0] = None
        return p

    def post(x: Array, u: Array) -> Array:
        p = prepared(np.asarray(u))
        # the state is kept as (n, N) C-contiguous; the right-hand side sees its (N, n) view, so
        # that a column x[:, i] is contiguous (and np.empty_like(x) keeps that layout)
        xt = np.array(np.asarray(x, dtype=np.float64).T, order="C", copy=True)
        n, rows = xt.shape
        tmp = np.empty_like(xt)
        acc = np.empty_like(xt)
        for _ in range(steps):
            k0 = _stage_rows(rhs(xt.T, p), rows, n)
            first(k0, h2, xt, tmp)
            k1 = _stage_rows(rhs(tmp.T, p), rows, n)
            second(k0, k1, h2, xt, acc, tmp)
            del k0, k1
            k2 = _stage_rows(rhs(tmp.T, p), rows, n)
            third(k2, h, xt, acc, tmp)
            del k2
            k3 = _stage_rows(rhs(tmp.T, p), rows, n)
            last(k3, h6, acc, xt)
            del k3
        return xt.T

    return post


def rk4_trajectory_end(
    rhs: Callable[[Array, Array], Array],
    x: Array,
    u: Array,
    tau: float,
    steps: int,
    disturbance: Callable[[int], Array] | None = None,
) -> Array:
    """Integrate ``x_dot = rhs(x, u) + w`` finely; ``disturbance(k)`` gives ``w`` of sub-step ``k``.

    Used by the soundness checks (the "true" sampled dynamics): ``w`` is held constant over each
    sub-step, so every sampled trajectory is a solution of the disturbed system up to the RK4
    error of the fine step.
    """
    h = tau / steps
    x = np.array(x, dtype=np.float64, copy=True)
    for k in range(steps):
        w = 0.0 if disturbance is None else disturbance(k)

        def f(z: Array, w: Array | float = w) -> Array:
            return np.asarray(rhs(z, u), dtype=np.float64) + w

        k0 = f(x)
        k1 = f(x + h / 2 * k0)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h * k2)
        x = x + h / 6 * (k0 + 2 * k1 + 2 * k2 + k3)
    return x
