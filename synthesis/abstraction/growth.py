"""Growth bounds: over-approximations of how far a cell's reachable set spreads in one period.

A growth bound is a callable ``radius_post(r, x, u) -> r'`` on arrays with one row per
(cell, input) pair; ``r`` is the cell radius (plus measurement error), ``x`` the cell centre before
integration. Either the user gives one in closed form, or one is built from a Lipschitz matrix
function ``L(u)``: ``r' = e^{L(u) tau} r + int_0^tau e^{L(u) s} w ds``, by
:func:`lipschitz_growth_bound` as SCOTS does (integrating ``r_dot = L(u) r + w`` with RK4), or by
:func:`validated_growth_bound` with the matrix exponential bounded from above (what
:func:`synthesis.abstraction.problem_abstraction.abstract_problem` uses).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

Array = np.ndarray
GrowthBound = Callable[[Array, Array, Array], Array]


def lipschitz_growth_bound(
    lipschitz: Callable[[Array], Array],
    w: Sequence[float] | Array,
    tau: float,
    steps: int = 10,
) -> GrowthBound:
    """The general growth bound from a Lipschitz matrix function ``L(u)`` and a disturbance bound.

    ``lipschitz(u)`` takes (N, m) inputs and returns (N, n, n) matrices whose diagonal bounds
    ``d f_i / d x_i`` and whose off-diagonal entries bound ``|d f_i / d x_j|``; negative
    off-diagonal entries are replaced by their absolute values. ``w`` bounds ``|w_i|``.
    """
    if steps < 1 or not tau > 0:
        raise ValueError(f"lipschitz_growth_bound needs tau > 0 and steps >= 1 (tau={tau})")
    w_arr = np.asarray(w, dtype=float)
    if np.any(w_arr < 0):
        raise ValueError(f"disturbance bound must be non-negative, got {tuple(w_arr)}")
    h = tau / steps

    def radius_post(r: Array, x: Array, u: Array) -> Array:
        r = np.array(r, dtype=float, copy=True)
        L = _metzler(lipschitz, u, r.shape[1])
        if L.shape[0] not in (1, len(r)):
            raise ValueError(
                f"lipschitz(u) must return shape (N, {r.shape[1]}, {r.shape[1]}), got {L.shape}"
            )

        def f(z: Array) -> Array:
            return np.einsum("kij,kj->ki", L, z) + w_arr

        for _ in range(steps):
            k0 = f(r)
            k1 = f(r + h / 2 * k0)
            k2 = f(r + h / 2 * k1)
            k3 = f(r + h * k2)
            r = r + h / 6 * (k0 + 2 * k1 + 2 * k2 + k3)
        return r

    return radius_post


def closed_form_growth_bound(fn: GrowthBound) -> GrowthBound:
    """Wrap a user's closed-form growth bound, checking the shape of what it returns."""

    def radius_post(r: Array, x: Array, u: Array) -> Array:
        out = np.asarray(fn(r, x, u), dtype=float)
        if out.shape != np.shape(r):
            raise ValueError(f"growth bound returned shape {out.shape}, expected {np.shape(r)}")
        return out

    return radius_post


def _metzler(lipschitz: Callable[[Array], Array], u: Array, n: int) -> Array:
    L = np.array(lipschitz(np.asarray(u, dtype=float)), dtype=float, copy=True)
    if L.ndim != 3 or L.shape[1:] != (n, n):
        raise ValueError(f"lipschitz(u) must return shape (N, {n}, {n}), got {L.shape}")
    if not np.all(np.isfinite(L)):
        raise ValueError("lipschitz(u) returned a non-finite entry")
    off = ~np.eye(n, dtype=bool)
    L[:, off] = np.abs(L[:, off])
    return L


def exponential_bounds(L: Array, tau: float, order: int = 8) -> tuple[Array, Array]:
    """Entrywise upper bounds ``(A, B)`` of ``e^{L tau}`` and ``int_0^tau e^{L s} ds`` for Metzler
    matrices ``L`` (N, n, n) (off-diagonal entries >= 0), validated: the Taylor series to
    ``order`` over ``h = tau / 2^s`` plus a bound of its remainder (zero when ``L`` is nilpotent
    of lower order), then ``s`` squarings ``A(2h) = A(h)^2``, ``B(2h) = B(h) + A(h) B(h)``.

    With ``c = max(0, -min diag L)`` and ``M = L + c I >= 0``: ``e^{L t} = e^{-c t} e^{M t}``,
    every term of ``e^{M t}``'s series is >= 0, and an entry of the remainder after ``order``
    terms is at most ``|| (M t)^(order+1) ||_inf / (order+1)! * e^{||M t||_inf}``; products of
    entrywise upper bounds of non-negative matrices are upper bounds of the products.
    """
    N, n, _ = L.shape
    c = np.maximum(0.0, -np.min(np.diagonal(L, axis1=1, axis2=2), axis=1))
    M = L + c[:, None, None] * np.eye(n)
    norm = float(np.abs(M).sum(axis=2).max()) * tau if N else 0.0
    s = max(0, math.ceil(math.log2(norm / 0.25))) if norm > 0 else 0
    h = tau / 2**s
    Mh = M * h
    eye = np.broadcast_to(np.eye(n), (N, n, n))
    term = eye.copy()
    A = eye.copy()  # sum_k (M h)^k / k!
    B = eye.copy()  # sum_k (M h)^k / (k+1)!   (times h: the integral)
    for k in range(1, order + 1):
        term = term @ Mh / k
        A = A + term
        B = B + term / (k + 1)
    nxt = term @ Mh / (order + 1)  # (M h)^(order+1) / (order+1)!
    rest = np.abs(nxt).sum(axis=2).max(axis=1) * np.exp(np.abs(Mh).sum(axis=2).max(axis=1))
    A = A + rest[:, None, None]
    B = h * (B + rest[:, None, None])
    for _ in range(s):
        B = B + A @ B
        A = A @ A
    return np.exp(-c * tau)[:, None, None] * A, B


def validated_growth_bound(
    lipschitz: Callable[[Array], Array],
    w: Sequence[float] | Array,
    tau: float,
    *,
    rounding: float = 1e-12,
) -> GrowthBound:
    """The growth bound ``r' = e^{L(u) tau} r + int_0^tau e^{L(u) s} ds w`` with the matrix
    exponential bounded from above (:func:`exponential_bounds`), not integrated: it covers the
    exact solutions of ``x_dot = f(x, u) + w`` whatever ``L`` is. ``rounding`` (relative to
    ``1 + |x|`` and to ``r'``) covers floating-point rounding in the post and the robot.
    The input rows are grouped, so ``L`` is expanded once per distinct input.
    """
    if not tau > 0 or not np.isfinite(tau):
        raise ValueError(f"validated_growth_bound needs a finite tau > 0 (tau={tau})")
    w_arr = np.asarray(w, dtype=float)
    if np.any(w_arr < 0) or not np.all(np.isfinite(w_arr)):
        raise ValueError(f"disturbance bound must be finite and >= 0, got {tuple(w_arr)}")

    def radius_post(r: Array, x: Array, u: Array) -> Array:
        r = np.asarray(r, dtype=float)
        u = np.asarray(u, dtype=float).reshape(len(r), -1)
        n = r.shape[1]
        uniq, inv = np.unique(u, axis=0, return_inverse=True)
        A, B = exponential_bounds(_metzler(lipschitz, uniq, n), tau)
        inv = inv.reshape(-1)
        out = np.einsum("kij,kj->ki", A[inv], r) + (B @ w_arr)[inv]
        out = out * (1 + rounding) + rounding * (1 + np.abs(np.asarray(x, dtype=float)))
        return out

    return radius_post
