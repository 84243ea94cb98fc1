"""The disturbed heading held by an inner compass loop (``ABoCD-HeadingHold-v0``, issue 24 item 4).

The certificate rests on two facts, checked here on the environment's own simulator, not on the
abstraction's model: the loop keeps the heading error within ``Delta = d3 / k + eps``, and a
simulated step from a cell lands in a successor cell of the abstraction (whose position
disturbance is raised by ``v Delta``).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import abocd_gym  # noqa: F401
from abocd_gym.heading_hold import HeadingHold, hold_disturbance
from synthesis.abstraction.growth import validated_growth_bound
from synthesis.abstraction.problem_abstraction import build_problem_abstraction

ENV_ID = "ABoCD-HeadingHold-v0"


def test_the_loop_keeps_the_heading_error_and_the_deviation_bounded() -> None:
    hold = HeadingHold(gain=2.0, compass_error=0.035)
    d3, v, tau = 0.05, 0.3, 1.0
    bound = hold.bound(d3)
    assert bound == pytest.approx(0.05 / 2.0 + 0.035)
    rng = np.random.default_rng(0)
    worst_delta = worst_dev = 0.0
    for _ in range(3000):
        delta = rng.choice([-bound, bound]) if rng.random() < 0.3 else rng.uniform(-bound, bound)
        w3 = rng.choice([-d3, d3]) if rng.random() < 0.5 else rng.uniform(-d3, d3)
        e = hold.compass_error * (rng.choice([-1.0, 1.0]) if rng.random() < 0.5 else rng.random())
        om = rng.choice([0.0, np.pi / 2, -np.pi / 2])
        dev, new = hold.step(rng.uniform(-np.pi, np.pi), np.array([v, om]), tau, delta, w3, e)
        worst_delta = max(worst_delta, abs(new))
        worst_dev = max(worst_dev, float(np.abs(dev).max()))
    assert worst_delta <= bound + 1e-12
    assert worst_dev <= v * bound * tau + 1e-12
    # the bounds are nearly reached: the check is not vacuous
    assert worst_delta > 0.8 * bound and worst_dev > 0.3 * v * bound * tau


def test_an_error_outside_the_bound_shrinks_towards_it() -> None:
    hold = HeadingHold(gain=2.0, compass_error=0.0)
    _, new = hold.step(0.0, np.array([0.3, 0.0]), 1.0, 0.5, 0.0, 0.0)
    assert 0.0 < new < 0.5 * np.exp(-2.0) + 1e-12


def test_the_abstraction_takes_the_heading_error_as_position_disturbance() -> None:
    env = gym.make(ENV_ID).unwrapped
    hold = env.heading_hold
    assert hold is not None and env.heading_lattice
    d = env.disturbance
    assert d[2] > 0  # the physical heading is disturbed
    problem = env.control_problem
    extra = env.speed * (d[2] / hold.gain + hold.compass_error)
    assert problem.disturbance == pytest.approx((d[0] + extra, d[1] + extra, 0.0))
    assert problem.lattice_dims == (2,)
    assert hold_disturbance(None, env.speed, d) == tuple(float(v) for v in d)


@pytest.mark.parametrize("mode", ["uniform", "extreme"])
def test_simulated_steps_land_in_successor_cells(mode: str) -> None:
    env = gym.make(ENV_ID, disturbance_mode=mode).unwrapped
    pa = build_problem_abstraction(env.control_problem)
    a, g = pa.abstraction, pa.grid
    bound = env.heading_hold.bound(float(env.disturbance[2]))
    rng = np.random.default_rng(3)
    enabled = np.flatnonzero(a.code != 0)
    pairs = rng.choice(enabled, size=500, replace=False)
    env.reset(seed=5)
    checked = 0
    for p in pairs.tolist():
        cell, inp = divmod(p, a.n_inputs)
        lo, hi = g.cell_bounds(np.array([cell]))
        for _ in range(4):
            s = rng.uniform(lo[0], hi[0])
            s[2] = (lo[0, 2] + hi[0, 2]) / 2  # the lattice heading: the cell centre
            env.reset(options={"state": s})
            env.heading_offset = float(rng.choice([-bound, bound, rng.uniform(-bound, bound)]))
            env.step(inp)
            succ = set(a.successors(cell, inp))
            assert g.points_to_ids(g.wrap(env.state[None]))[0] in succ, (cell, inp, s)
            assert abs(env.heading_offset) <= bound + 1e-12
            checked += 1
    assert checked == 2000


@pytest.mark.parametrize("raised", [True, False])
def test_a_step_stays_in_the_growth_bound_only_with_the_raised_disturbance(raised: bool) -> None:
    """From a point state (radius 0), the abstraction's growth bound around the undisturbed
    post must hold the simulated step: with the raised disturbance it does, with the bare
    position disturbance (the heading error ignored) some extreme steps leave it."""
    env = gym.make(ENV_ID, disturbance_mode="extreme").unwrapped
    problem = env.control_problem
    w = problem.disturbance if raised else (*env.disturbance[:2], 0.0)
    radius = validated_growth_bound(problem.lipschitz, w, problem.tau)
    bound = env.heading_hold.bound(float(env.disturbance[2]))
    rng = np.random.default_rng(11)
    outside = 0
    for _ in range(1500):
        s = np.array(
            [rng.uniform(1.0, 3.0), rng.uniform(1.0, 3.0), rng.integers(-2, 2) * np.pi / 2]
        )
        a = int(rng.integers(len(env.inputs)))
        env.reset(options={"state": s})
        env.heading_offset = float(rng.choice([-bound, bound]))
        env.step(a)
        nominal = problem.flow(s[None], env.inputs[a][None], problem.tau)[0]
        r = radius(np.zeros((1, 3)), s[None], env.inputs[a][None])[0]
        outside += bool(np.any(np.abs(env.state[:2] - nominal[:2]) > r[:2]))
    assert (outside == 0) if raised else (outside > 100)


def test_a_held_heading_episode_reports_its_offset() -> None:
    env = gym.make(ENV_ID)
    _, info = env.reset(seed=0)
    offsets = [info["heading_offset"]]
    for _ in range(50):
        _, _, term, trunc, info = env.step(0)
        offsets.append(info["heading_offset"])
        if term or trunc:
            break
    assert len(set(offsets)) > 1  # the physical heading moves off the lattice
    env.close()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"heading_hold": {"gain": 2.0}}, "missing: \\['compass_error'\\]"),
        ({"heading_hold": {"gain": 2.0, "compass_error": 0.1, "k": 1}}, "unknown: \\['k'\\]"),
        ({"heading_hold": {"gain": -1.0, "compass_error": 0.1}}, "gain must be a positive"),
        ({"heading_hold": "strong"}, "must be a table"),
        (
            {"heading_hold": {"gain": 2.0, "compass_error": 0.1}, "heading_lattice": False},
            "needs heading_lattice",
        ),
    ],
)
def test_bad_heading_hold_settings_are_named(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        gym.make("ABoCD-Tiles-v0", disturbance=[0.01, 0.01, 0.05], **kwargs)
