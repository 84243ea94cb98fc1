"""Robot dynamics: vectorised right-hand sides, Lipschitz matrices and the true simulator.

The dynamics are picklable frozen dataclasses so that their bound methods ``rhs`` and
``lipschitz`` can be put into a :class:`synthesis.problem.ControlProblem` and shipped to worker
processes. The continuous-time model is ``x_dot = rhs(x, u) + w`` with ``|w_i| <= bound_i``;
:func:`simulate` is the environment's ground truth: a fixed-step classical RK4 over one sampling
period with ``u`` and ``w`` held constant (a measurable disturbance within the bound, so the grid
abstraction's over-approximation stays sound).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

Array = np.ndarray


@dataclass(frozen=True)
class Unicycle:
    """``x_dot = v cos(th)``, ``y_dot = v sin(th)``, ``th_dot = omega``; input ``u = (v, omega)``.

    The heading (state dimension 2) is periodic over ``[-pi, pi)``.
    """

    name: str = "unicycle"

    state_dim: int = 3
    input_dim: int = 2
    periodic: tuple[int, ...] = (2,)
    state_names: tuple[str, ...] = ("x", "y", "theta")

    def rhs(self, x: Array, u: Array) -> Array:
        """Vectorised right-hand side: ``x`` (N, 3), ``u`` (N, 2) -> (N, 3)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        u = np.atleast_2d(np.asarray(u, dtype=float))
        v, om = u[:, 0], u[:, 1]
        th = x[:, 2]
        out = np.empty((max(len(x), len(u)), 3))
        out[:, 0] = v * np.cos(th)
        out[:, 1] = v * np.sin(th)
        out[:, 2] = om
        return out

    def rhs_one(self, x: Sequence[float], u: Sequence[float]) -> tuple[float, ...]:
        """The right-hand side for one state and input, in plain floats (fast path)."""
        th = x[2]
        return (u[0] * math.cos(th), u[0] * math.sin(th), u[1])

    def lipschitz(self, u: Array) -> Array:
        """Growth-bound matrix ``L(u)`` (N, 3, 3): ``|d f_i / d x_j|`` bounded over the state space
        (off-diagonal), here ``L[0, 2] = L[1, 2] = |v|`` and zero elsewhere."""
        u = np.atleast_2d(np.asarray(u, dtype=float))
        out = np.zeros((len(u), 3, 3))
        out[:, 0, 2] = np.abs(u[:, 0])
        out[:, 1, 2] = np.abs(u[:, 0])
        return out


@dataclass(frozen=True)
class PointRobot:
    """``x_dot = u`` in the plane; input ``u = (vx, vy)``; no periodic dimension."""

    name: str = "point"

    state_dim: int = 2
    input_dim: int = 2
    periodic: tuple[int, ...] = ()
    state_names: tuple[str, ...] = ("x", "y")

    def rhs(self, x: Array, u: Array) -> Array:
        """Vectorised right-hand side: ``x`` (N, 2), ``u`` (N, 2) -> (N, 2)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        u = np.atleast_2d(np.asarray(u, dtype=float))
        return np.broadcast_to(u[:, :2], (max(len(x), len(u)), 2)).copy()

    def rhs_one(self, x: Sequence[float], u: Sequence[float]) -> tuple[float, ...]:
        """The right-hand side for one state and input, in plain floats (fast path)."""
        return (u[0], u[1])

    def lipschitz(self, u: Array) -> Array:
        """Growth-bound matrix (N, 2, 2): zero (the flow does not depend on the state)."""
        u = np.atleast_2d(np.asarray(u, dtype=float))
        return np.zeros((len(u), 2, 2))


Dynamics = Unicycle | PointRobot

MODELS: dict[str, type] = {"unicycle": Unicycle, "point": PointRobot}


def make_dynamics(model: str) -> Dynamics:
    """The dynamics called ``model`` (``"unicycle"`` or ``"point"``)."""
    if model not in MODELS:
        raise ValueError(f"unknown robot model {model!r}; known: {', '.join(sorted(MODELS))}")
    return MODELS[model]()


def wrap_angle(th: Array | float) -> Array | float:
    """Map angles into ``[-pi, pi)``."""
    if isinstance(th, float):
        return (th + math.pi) % (2 * math.pi) - math.pi
    return (np.asarray(th) + math.pi) % (2 * math.pi) - math.pi


def _simulate_one(
    dynamics: Dynamics, x: Array, u: Array, w: Array, h: float, substeps: int
) -> Array:
    """RK4 of one state in plain floats (the same arithmetic as the batched path)."""
    uu = [float(v) for v in u]
    ww = [float(v) for v in w]
    z = [float(v) for v in x]
    n = len(z)
    f = dynamics.rhs_one
    rng = range(n)
    for _ in range(substeps):
        d0 = f(z, uu)
        k0 = [d0[i] + ww[i] for i in rng]
        d1 = f([z[i] + 0.5 * h * k0[i] for i in rng], uu)
        k1 = [d1[i] + ww[i] for i in rng]
        d2 = f([z[i] + 0.5 * h * k1[i] for i in rng], uu)
        k2 = [d2[i] + ww[i] for i in rng]
        d3 = f([z[i] + h * k2[i] for i in rng], uu)
        k3 = [d3[i] + ww[i] for i in rng]
        z = [z[i] + (h / 6.0) * (k0[i] + 2.0 * k1[i] + 2.0 * k2[i] + k3[i]) for i in rng]
    for i in dynamics.periodic:
        z[i] = wrap_angle(z[i])
    return np.asarray(z, dtype=float)


def simulate(
    dynamics: Dynamics,
    x: Array,
    u: Array,
    w: Array,
    tau: float,
    substeps: int = 20,
) -> Array:
    """One sampling period of ``x_dot = rhs(x, u) + w`` with ``u``, ``w`` constant.

    Classical fixed-step RK4 with ``substeps`` steps of ``tau / substeps``; periodic dimensions
    are wrapped into ``[-pi, pi)`` at the end. Works on one state (n,) or a batch (N, n).
    """
    x = np.asarray(x, dtype=float)
    h = float(tau) / int(substeps)
    if x.ndim == 1 and np.ndim(u) == 1 and np.ndim(w) == 1:
        return _simulate_one(dynamics, x, u, w, h, int(substeps))
    single = x.ndim == 1
    xs = np.atleast_2d(x).copy()
    us = np.atleast_2d(np.asarray(u, dtype=float))
    ws = np.atleast_2d(np.asarray(w, dtype=float))

    def f(z: Array) -> Array:
        return dynamics.rhs(z, us) + ws

    for _ in range(int(substeps)):
        k0 = f(xs)
        k1 = f(xs + 0.5 * h * k0)
        k2 = f(xs + 0.5 * h * k1)
        k3 = f(xs + h * k2)
        xs = xs + (h / 6.0) * (k0 + 2.0 * k1 + 2.0 * k2 + k3)
    for i in dynamics.periodic:
        xs[:, i] = wrap_angle(xs[:, i])
    return xs[0] if single else xs
