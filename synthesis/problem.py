"""The continuous output-feedback control problem, as plain data.

A :class:`ControlProblem` is what an environment of :mod:`abocd_gym` poses and what the
synthesizer is handed: the sampled nonlinear dynamics with a bounded disturbance, the finite
input set, the sensor (tile colours or a noisy position), the state-based predicates of the
task, the start region and the LTL formula. Nothing here depends on Gymnasium.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

Array = np.ndarray
RHS = Callable[[Array, Array], Array]
"""Vectorised right-hand side ``f(x, u) -> x_dot``; ``x`` is (N, n), ``u`` is (N, m)."""
Lipschitz = Callable[[Array], Array]
"""Vectorised Lipschitz matrix ``L(u) -> (N, n, n)`` of the right-hand side (growth bounds)."""
Flow = Callable[[Array, Array, float], Array]
"""Vectorised exact sampled solution ``flow(x, u, tau) -> x(tau)`` of ``x_dot = rhs(x, u)``."""


@dataclass(frozen=True)
class Box:
    """A closed axis-aligned box ``[lo, hi]``."""

    lo: tuple[float, ...]
    hi: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.lo) != len(self.hi):
            raise ValueError(f"box bounds differ in dimension: lo={self.lo}, hi={self.hi}")
        if any(a > b for a, b in zip(self.lo, self.hi, strict=True)):
            raise ValueError(f"box has lo > hi: lo={self.lo}, hi={self.hi}")

    @property
    def dim(self) -> int:
        return len(self.lo)

    def contains(self, points: Array) -> Array:
        """Vectorised membership of ``points`` (N, >=dim); only the first ``dim`` columns count."""
        p = np.atleast_2d(np.asarray(points, dtype=float))[:, : self.dim]
        return np.all((p >= np.asarray(self.lo)) & (p <= np.asarray(self.hi)), axis=1)

    def intersects(self, other: Box) -> bool:
        """True when the closed boxes share a point (in their common leading dimensions)."""
        d = min(self.dim, other.dim)
        return all(self.lo[i] <= other.hi[i] and other.lo[i] <= self.hi[i] for i in range(d))

    def overlaps(self, other: Box) -> bool:
        """True when the boxes share interior (touching faces do not count)."""
        d = min(self.dim, other.dim)
        return all(self.lo[i] < other.hi[i] and other.lo[i] < self.hi[i] for i in range(d))

    def inside(self, other: Box) -> bool:
        """True when this box lies within ``other`` (in their common leading dimensions)."""
        d = min(self.dim, other.dim)
        return all(other.lo[i] <= self.lo[i] and self.hi[i] <= other.hi[i] for i in range(d))


@dataclass(frozen=True)
class TileSensor:
    """Fig. 1: the robot senses only the colour of the floor tile under its position.

    ``colours[0]`` is the plain floor; ``tiles`` are coloured boxes over the position
    coordinates (the first two state dimensions), each with an index into ``colours``.
    A position on the shared edge of two tiles may read either colour (set-valued sensor).

    The environments' sensor reads tiles as half-open boxes ``[lo, hi)`` (one reading per point,
    :func:`synthesis.abstraction.maps.tile_reading`); ``bounds`` (the arena) closes them at its
    upper faces: a position on the top / right edge of the arena reads the tile just inside.
    """

    colours: tuple[str, ...]
    tiles: tuple[tuple[Box, int], ...]
    bounds: Box | None = None

    @property
    def n_observations(self) -> int:
        return len(self.colours)


@dataclass(frozen=True)
class NoisyPositionSensor:
    """Fig. 2: the position is measured with an error of at most ``epsilon`` per coordinate.

    For the abstraction the measurement space is quantised by the grid ``(lb, ub, eta)`` over
    the position coordinates (the relation gamma: a measurement maps to its grid cell).
    """

    epsilon: float
    lb: tuple[float, ...]
    ub: tuple[float, ...]
    eta: tuple[float, ...]


Sensor = TileSensor | NoisyPositionSensor


@dataclass(frozen=True)
class ControlProblem:
    """A sampled, disturbed nonlinear robot with an output-feedback LTL task.

    The continuous-time dynamics are ``x_dot = rhs(x, u) + w`` with ``|w_i| <= disturbance[i]``,
    sampled with period ``tau`` under piecewise-constant inputs taken from ``inputs``.
    ``periodic`` lists the state dimensions that wrap around (a heading in ``[lb, ub)``).
    ``predicates`` maps each atomic proposition of ``formula`` to the boxes (over the leading
    position coordinates) where it holds; ``outside`` names the proposition that also holds
    outside ``[state_lb, state_ub]`` in the position coordinates (leaving the arena is a
    violation). ``eta`` is the default abstraction resolution.

    ``flow``, when given, is the exact solution of the undisturbed dynamics over ``tau`` (the
    robot's own step, in closed form): the abstraction integrates with it, so the growth bound
    is the only over-approximation. Without it the abstraction integrates ``rhs`` with RK4 in
    ``integration_steps`` steps (SCOTS's semantics: sound up to RK4's error, which has no term in
    the growth bound). :attr:`integration` names which; it is part of the abstraction's digest.

    ``lattice_dims`` are dimensions whose value at every sampling instant lies exactly on the
    abstraction grid's cell centres (a heading that only changes by whole grid steps and has no
    disturbance): the start region and the dynamics keep it there, so the abstraction may start
    from a radius of ``lattice_tolerance`` instead of the half cell in those dimensions.
    """

    name: str
    state_lb: tuple[float, ...]
    state_ub: tuple[float, ...]
    eta: tuple[float, ...]
    inputs: tuple[tuple[float, ...], ...]
    input_names: tuple[str, ...]
    rhs: RHS
    lipschitz: Lipschitz
    tau: float
    disturbance: tuple[float, ...]
    sensor: Sensor
    predicates: dict[str, tuple[Box, ...]]
    start: Box
    formula: str
    periodic: tuple[int, ...] = ()
    outside: str | None = "obstacle"
    position_dims: tuple[int, ...] = (0, 1)
    integration_steps: int = 10
    lattice_dims: tuple[int, ...] = ()
    lattice_tolerance: float = 1e-9
    extra: dict[str, object] = field(default_factory=dict)
    flow: Flow | None = None

    @property
    def integration(self) -> str:
        """``"exact"`` (``flow``) or ``"rk4:<steps>"``: how the abstraction integrates."""
        return "exact" if self.flow is not None else f"rk4:{int(self.integration_steps)}"

    @property
    def state_dim(self) -> int:
        return len(self.state_lb)

    @property
    def input_array(self) -> Array:
        return np.asarray(self.inputs, dtype=float)

    @property
    def propositions(self) -> tuple[str, ...]:
        return tuple(sorted(self.predicates))

    def arena(self) -> Box:
        """The position box of the arena."""
        return Box(
            tuple(self.state_lb[i] for i in self.position_dims),
            tuple(self.state_ub[i] for i in self.position_dims),
        )


def boxes_contain(boxes: Sequence[Box], points: Array) -> Array:
    """Vectorised: does any of ``boxes`` contain each point?"""
    p = np.atleast_2d(np.asarray(points, dtype=float))
    out = np.zeros(len(p), dtype=bool)
    for b in boxes:
        out |= b.contains(p)
    return out
