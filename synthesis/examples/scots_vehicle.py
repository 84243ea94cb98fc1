"""SCOTS v0.2's ``examples/vehicle``: the abstraction benchmark's reference problem.

The bicycle model ``x1' = u1 cos(alpha + x3) / cos(alpha)``, ``x2' = u1 sin(alpha + x3) /
cos(alpha)``, ``x3' = u1 tan(u2)`` with ``alpha = atan(tan(u2) / 2)``, sampled with RK4 (tau 0.3,
10 steps), its closed-form growth bound and its 15 obstacle boxes, exactly as in
``../shared/anchors/scots_vehicle.md``. Three right-hand sides compute the same model, as a user
of :func:`synthesis.abstraction.integrate.rk4_post` might write it:

- ``"plain"``: numpy, SCOTS's formula with ``cos`` and ``sin``;
- ``"numpy"``: numpy, one ``tan`` of the half angle instead of ``cos`` and ``sin``;
- ``"compiled"``: the same half-angle arithmetic in two small C loops around numpy's vectorised
  ``tan`` (the default; SCOTS's lambdas are compiled C++ too).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from synthesis.abstraction.grid import UniformGrid

try:
    from synthesis.examples import _scots_vehicle as _compiled
except ImportError:  # pragma: no cover - depends on the build
    _compiled = None

Array = np.ndarray

COMPILED = _compiled is not None
"""Whether :func:`rhs_compiled` runs the compiled loops (``False``: it is :func:`rhs_numpy`)."""

OBSTACLES = (
    (1.0, 1.2, 0.0, 9.0),
    (2.2, 2.4, 0.0, 5.0),
    (2.2, 2.4, 6.0, 10.0),
    (3.4, 3.6, 0.0, 9.0),
    (4.6, 4.8, 1.0, 10.0),
    (5.8, 6.0, 0.0, 6.0),
    (5.8, 6.0, 7.0, 10.0),
    (7.0, 7.2, 1.0, 10.0),
    (8.2, 8.4, 0.0, 8.5),
    (8.4, 9.3, 8.3, 8.5),
    (9.3, 10.0, 7.1, 7.3),
    (8.4, 9.3, 5.9, 6.1),
    (9.3, 10.0, 4.7, 4.9),
    (8.4, 9.3, 3.5, 3.7),
    (9.3, 10.0, 2.3, 2.5),
)

TAU = 0.3
RK4_STEPS = 10


def input_terms(u: Array) -> Array:
    """Input-only terms of the plain right-hand side: (alpha, u1, cos alpha, u1 tan u2)."""
    u = np.asarray(u, dtype=float)
    tu2 = np.tan(u[:, 1])
    alpha = np.arctan(tu2 / 2.0)
    return np.stack([alpha, u[:, 0], np.cos(alpha), u[:, 0] * tu2], axis=1)


def rhs_plain(x: Array, p: Array) -> Array:
    """The bicycle model as SCOTS writes it, ``u1 cos(alpha + x3) / cos(alpha)`` etc."""
    s = p[:, 0] + x[:, 2]
    out = np.empty_like(x)
    out[:, 0] = p[:, 1] * np.cos(s) / p[:, 2]
    out[:, 1] = p[:, 1] * np.sin(s) / p[:, 2]
    out[:, 2] = p[:, 3]
    return out


def half_angle_terms(u: Array) -> Array:
    """Input-only terms of the half-angle right-hand sides: (alpha / 2, g, 2 g, u1 tan u2)."""
    p = input_terms(u)
    g = p[:, 1] / p[:, 2]
    return np.stack([p[:, 0] * 0.5, g, 2.0 * g, p[:, 3]], axis=0).T


def rhs_numpy(x: Array, p: Array) -> Array:
    """The bicycle model with one (SIMD) ``tan`` instead of ``cos`` and ``sin``.

    With ``t = tan(s / 2)``, ``s = alpha + x3``: ``cos s = 2 / (1 + t^2) - 1`` and
    ``sin s = 2 t / (1 + t^2)``, so ``x1' = q - g`` and ``x2' = q t`` with ``g = u1 / cos alpha``
    and ``q = 2 g / (1 + t^2)``. ``p`` is :func:`half_angle_terms`.
    """
    t = x[:, 2] * 0.5
    t += p[:, 0]
    np.tan(t, out=t)
    q = t * t
    q += 1.0
    np.divide(p[:, 2], q, out=q)
    out = np.empty_like(x)
    np.subtract(q, p[:, 1], out=out[:, 0])
    np.multiply(q, t, out=out[:, 1])
    out[:, 2] = p[:, 3]
    return out


def rhs_compiled(x: Array, p: Array) -> Array:
    """:func:`rhs_numpy` with its arithmetic in two compiled loops (``synthesis/_scots_vehicle.c``:
    the same operations, the same result bit for bit) around numpy's vectorised ``tan``. Falls
    back to :func:`rhs_numpy` when the extension is not built (:data:`COMPILED`)."""
    if _compiled is None:
        return rhs_numpy(x, p)
    rows = x.shape[0]
    t = np.empty(rows)
    out = np.empty((x.shape[1], rows)).T  # columns contiguous, like np.empty_like(x) of a view
    cols = [x[:, 2], p[:, 0], p[:, 1], p[:, 2], p[:, 3]]
    try:  # columns of the column-major arrays rk4_post hands over are contiguous already
        _compiled.half_angle(cols[0], cols[1], t)
    except TypeError:
        cols = [np.ascontiguousarray(c, dtype=np.float64) for c in cols]
        _compiled.half_angle(cols[0], cols[1], t)
    np.tan(t, out=t)
    _compiled.bicycle_from_tan(t, *cols[2:], out[:, 0], out[:, 1], out[:, 2])
    return out


RHS: dict[str, tuple[Callable[[Array, Array], Array], Callable[[Array], Array]]] = {
    "plain": (rhs_plain, input_terms),
    "numpy": (rhs_numpy, half_angle_terms),
    "compiled": (rhs_compiled, half_angle_terms),
}


def radius_post(r: Array, x: Array, u: Array) -> Array:
    """SCOTS's closed-form growth bound of the vehicle (centre before integration unused)."""
    u = np.asarray(u, dtype=float)
    tu2 = np.tan(u[:, 1])
    c = np.abs(u[:, 0]) * np.sqrt(tu2 * tu2 / 4.0 + 1.0)
    r = np.array(r, dtype=float, copy=True)
    spread = c * r[:, 2]
    spread *= TAU
    r[:, 0] += spread
    r[:, 1] += spread
    return r


def avoid(x: Array, eta: Sequence[float] = (0.2, 0.2, 0.2)) -> Array:
    """SCOTS's obstacle rule: centre within an obstacle box inflated by ``eta / 2 + 1e-10``."""
    x = np.asarray(x, dtype=float)
    c0 = eta[0] / 2.0 + 1e-10
    c1 = eta[1] / 2.0 + 1e-10
    out = np.zeros(len(x), dtype=bool)
    for h0, h1, h2, h3 in OBSTACLES:
        out |= (
            (h0 - c0 <= x[:, 0])
            & (x[:, 0] <= h1 + c0)
            & (h2 - c1 <= x[:, 1])
            & (x[:, 1] <= h3 + c1)
        )
    return out


def vehicle_example(
    *,
    rhs: str = "compiled",
    lb: Sequence[float] = (0, 0, -3.5),
    ub: Sequence[float] = (10, 10, 3.5),
) -> dict[str, object]:
    """The pieces of SCOTS v0.2's ``examples/vehicle``: grids, post, growth bound, avoid.

    ``rhs`` picks the right-hand side (see the module docstring); ``lb`` / ``ub`` shrink the
    state grid for quick tests.
    """
    from synthesis.abstraction.integrate import rk4_post

    if rhs not in RHS:
        raise ValueError(f"unknown vehicle right-hand side {rhs!r}; choose from {sorted(RHS)}")
    f, prepare = RHS[rhs]
    return {
        "state_grid": UniformGrid(lb, ub, (0.2, 0.2, 0.2)),
        "input_grid": UniformGrid((-1, -1), (1, 1), (0.3, 0.3)),
        "post": rk4_post(f, TAU, RK4_STEPS, prepare=prepare),
        "radius_post": radius_post,
        "avoid": avoid,
    }


def true_rhs(x: Array, u: Array) -> Array:
    """The vehicle's right-hand side on raw inputs (for soundness sampling)."""
    return rhs_plain(x, input_terms(u))
