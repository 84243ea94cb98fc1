"""The abstraction covers the environment's own step: exact flow, validated growth bound, and
every parameter of the step in the digest (issue 11, "integration is not covered")."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import abocd_gym  # noqa: F401
from abocd_gym.dynamics import simulate, wrap_angle
from synthesis.abstraction.growth import (
    exponential_bounds,
    lipschitz_growth_bound,
    validated_growth_bound,
)
from synthesis.abstraction.problem_abstraction import abstract_problem, build_problem_abstraction

ENVS = (
    "ABoCD-Tiles-v0",
    "ABoCD-NoisyPosition-v0",
    "ABoCD-PointTiles-v0",
    "ABoCD-PointNoisyPosition-v0",
)


def _expm_reference(M: np.ndarray) -> np.ndarray:
    """exp(M) by scaling and squaring a 30-term Taylor series (an independent computation)."""
    s = max(0, int(math.ceil(math.log2(max(np.abs(M).sum(axis=1).max(), 1e-300)))) + 4)
    A = M / 2**s
    out, term = np.eye(len(M)), np.eye(len(M))
    for k in range(1, 31):
        term = term @ A / k
        out = out + term
    for _ in range(s):
        out = out @ out
    return out


def test_exponential_bounds_cover_the_matrix_exponential_and_its_integral() -> None:
    rng = np.random.default_rng(0)
    n, N, tau = 3, 40, 1.3
    L = rng.uniform(0.0, 1.5, (N, n, n))
    diag = rng.uniform(-2.0, 1.5, (N, n))
    L[:, np.arange(n), np.arange(n)] = diag
    A, B = exponential_bounds(L, tau)
    for k in range(N):
        ref = _expm_reference(L[k] * tau)
        aug = np.zeros((2 * n, 2 * n))  # exp([[L, I], [0, 0]] t): top right = int_0^t e^{Ls} ds
        aug[:n, :n], aug[:n, n:] = L[k], np.eye(n)
        ref_int = _expm_reference(aug * tau)[:n, n:]
        assert np.all(A[k] >= ref * (1 - 1e-12)), k
        assert np.all(B[k] >= ref_int * (1 - 1e-12)), k
        assert np.all(A[k] <= ref * 1.01 + 1e-3)  # and not loose
    # nilpotent (the unicycle's L): the series ends, no remainder
    Lu = np.zeros((1, 3, 3))
    Lu[0, 0, 2] = Lu[0, 1, 2] = 0.3
    A, B = exponential_bounds(Lu, 1.0)
    assert np.allclose(A[0], np.eye(3) + Lu[0], rtol=0, atol=1e-15)
    assert np.allclose(B[0], np.eye(3) + Lu[0] / 2, rtol=0, atol=1e-15)


def test_validated_growth_bound_covers_what_rk4_underestimates() -> None:
    """x' = 3 x: a spread r grows to r e^3 = 20.09 r in one second. RK4 of r' = L r with one
    step gives 16.4 r (the old bound, integrated like the post); the validated one covers it."""
    lip = lambda u: np.full((len(u), 1, 1), 3.0)  # noqa: E731
    r, x, u = np.array([[1.0]]), np.array([[0.0]]), np.array([[0.0]])
    old = lipschitz_growth_bound(lip, [0.0], 1.0, steps=1)(r, x, u)[0, 0]
    new = validated_growth_bound(lip, [0.0], 1.0)(r, x, u)[0, 0]
    assert old < math.exp(3.0) <= new < 1.001 * math.exp(3.0)
    # the disturbance term: int_0^1 e^{3 s} ds w = (e^3 - 1) / 3 w
    grown = validated_growth_bound(lip, [0.5], 1.0)(np.zeros((1, 1)), x, u)[0, 0]
    assert (math.exp(3.0) - 1) / 3 * 0.5 <= grown < 1.001 * (math.exp(3.0) - 1) / 3 * 0.5


@pytest.mark.parametrize("env_id", ENVS)
def test_the_environments_step_lands_in_the_abstract_successors(env_id: str) -> None:
    """States on cell corners and inside cells, the environment's own step (``simulate``, with
    the heading snapped to its lattice as ``step`` does) under corner and uniform disturbances:
    the end state's cell is always among the abstract successors."""
    env = gym.make(env_id).unwrapped
    problem = env.control_problem
    assert problem.integration == "exact"
    pa = build_problem_abstraction(problem)
    a, g = pa.abstraction, pa.grid
    rng = np.random.default_rng(7)
    enabled = np.flatnonzero(a.code != 0)
    pairs = rng.choice(enabled, size=min(300, len(enabled)), replace=False)
    w_bound = np.asarray(problem.disturbance)
    checked = 0
    for pair in pairs:
        cell, inp = divmod(int(pair), a.n_inputs)
        centre = g.ids_to_points(np.array([cell]))[0]
        succ = set(a.successors(cell, inp).tolist())
        for k in range(6):
            off = rng.choice([-0.5, 0.5], size=g.dim) if k < 3 else rng.uniform(-0.5, 0.5, g.dim)
            x0 = centre + off * g.eta
            if env.heading_lattice:
                x0[2] = centre[2]
            nw = len(w_bound)
            w = rng.choice([-1.0, 1.0], size=nw) if k % 2 else rng.uniform(-1, 1, nw)
            x1 = simulate(env.dynamics, x0, env.inputs[inp], w * w_bound, env.tau)
            if env.heading_lattice:
                x1[2] = wrap_angle(float(np.round(x1[2] / env.eta[2]) * env.eta[2]))
            assert int(g.points_to_ids(g.wrap(x1[None, :]))[0]) in succ, (cell, inp, x0, x1)
            checked += 1
    assert checked >= 6 * min(300, len(enabled))


def test_the_digest_names_the_robots_step() -> None:
    """The same grid maps for another disturbance bound or sampling time are another
    abstraction; ``substeps`` (the old integrator's step count) is no parameter any more."""
    base = gym.make("ABoCD-PointTiles-v0").unwrapped.control_problem
    other = gym.make("ABoCD-PointTiles-v0", disturbance=[0.0100001, 0.01]).unwrapped
    fs_a, fs_b = abstract_problem(base), abstract_problem(other.control_problem)
    assert np.array_equal(fs_a.succ_idx, fs_b.succ_idx)  # the grid cannot tell them apart
    assert fs_a.digest() != fs_b.digest()
    assert "integration=exact" in str(fs_a.meta["dynamics"])
    with pytest.raises(TypeError, match="substeps"):
        gym.make("ABoCD-PointTiles-v0", substeps=1)
