"""Growth bounds: over-approximations of how far a cell's reachable set spreads in one period.

A growth bound is a callable ``radius_post(r, x, u) -> r'`` on arrays with one row per
(cell, input) pair; ``r`` is the cell radius (plus measurement error), ``x`` the cell centre before
integration. Either the user gives one in closed form, or :func:`lipschitz_growth_bound` builds the
general one SCOTS uses: ``r' = e^{L(u) tau} r + int_0^tau e^{L(u) s} w ds``, computed by
integrating ``r_dot = L(u) r + w`` with the same RK4 as the post map.
"""

from __future__ import annotations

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
        L = np.array(lipschitz(np.asarray(u, dtype=float)), dtype=float, copy=True)
        if L.ndim != 3 or L.shape[1:] != (r.shape[1], r.shape[1]) or L.shape[0] not in (1, len(r)):
            raise ValueError(
                f"lipschitz(u) must return shape (N, {r.shape[1]}, {r.shape[1]}), got {L.shape}"
            )
        n = r.shape[1]
        off = ~np.eye(n, dtype=bool)
        L[:, off] = np.abs(L[:, off])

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
