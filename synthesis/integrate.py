"""Fixed-step classical Runge-Kutta (RK4) turning a vectorised right-hand side into a post map.

The evaluation order is SCOTS v0.2's: ``k0 = f(x)``, ``k1 = f(x + h/2 k0)``, ``k2 = f(x + h/2 k1)``,
``k3 = f(x + h k2)``, ``x += h/6 (k0 + 2 k1 + 2 k2 + k3)``, repeated ``steps`` times with
``h = tau / steps``. Rows are independent (one row per (cell, input) pair).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

Array = np.ndarray
PostMap = Callable[[Array, Array], Array]


def rk4_post(
    rhs: Callable[[Array, object], Array],
    tau: float,
    steps: int = 10,
    *,
    prepare: Callable[[Array], object] | None = None,
) -> PostMap:
    """The sampled post map ``post(x, u)`` of ``x_dot = rhs(x, u)`` over one period ``tau``.

    ``x`` is (N, n), ``u`` is (N, m); the result is a new (N, n) float64 array (column-major: the
    right-hand side is handed (N, n) views whose columns are contiguous, any layout it returns
    works, ``np.empty_like(x)`` is the fast one). When ``prepare`` is
    given it is called once per call of the post map with ``u`` and its result is handed to ``rhs``
    in place of ``u``: input-only terms of the right-hand side (the input is constant over the
    sampling period) are then computed once instead of ``4 * steps`` times.
    """
    if steps < 1:
        raise ValueError(f"rk4_post needs steps >= 1, got {steps}")
    if not tau > 0:
        raise ValueError(f"rk4_post needs tau > 0, got {tau}")
    h = tau / steps
    h2 = h / 2
    h6 = h / 6

    def post(x: Array, u: Array) -> Array:
        p = u if prepare is None else prepare(u)
        if isinstance(p, np.ndarray) and p.ndim == 2:
            p = np.asfortranarray(p)
        # the state is kept as (n, N) C-contiguous; the right-hand side sees its (N, n) view, so
        # that a column x[:, i] is contiguous (and np.empty_like(x) keeps that layout)
        xt = np.array(np.asarray(x, dtype=np.float64).T, order="C", copy=True)
        tmp = np.empty_like(xt)
        acc = np.empty_like(xt)
        for _ in range(steps):
            k = np.asarray(rhs(xt.T, p)).T  # k0
            np.multiply(k, h2, out=tmp)
            tmp += xt
            k1 = np.asarray(rhs(tmp.T, p)).T
            np.multiply(k1, 2.0, out=acc)
            acc += k
            np.multiply(k1, h2, out=tmp)
            del k, k1
            tmp += xt
            k2 = np.asarray(rhs(tmp.T, p)).T
            np.multiply(k2, h, out=tmp)
            tmp += xt
            k3 = np.asarray(rhs(tmp.T, p)).T
            np.multiply(k2, 2.0, out=tmp)
            del k2
            acc += tmp
            acc += k3
            del k3
            acc *= h6
            xt += acc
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
