"""End to end on the headline environments: abstraction, the default engine, the independent
certificate, and the refined controller (Thm. 1) driving the real, disturbed robot."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import abocd_gym  # noqa: F401
from synthesis.abstraction.problem_abstraction import abstract_problem
from synthesis.certificate import certify
from synthesis.controller.refinement import refined_controller_for
from synthesis.engines.registry import synthesize

EPISODES = 6


@pytest.fixture(scope="module", params=["ABoCD-Tiles-v0", "ABoCD-NoisyPosition-v0"])
def certified(request):
    env_id = request.param
    problem = gym.make(env_id).unwrapped.control_problem
    system = abstract_problem(problem)
    result = synthesize(system, problem.formula, timeout=300)
    assert result.realizable is True, result.report
    cert = certify(system, result.mealy, problem.formula)
    assert cert.ok, cert.reason
    return env_id, problem, result.mealy


@pytest.mark.parametrize("mode", ["uniform", "extreme"])
def test_certified_controller_drives_the_real_robot(certified, mode) -> None:
    """Zero violations on every step of every episode, and a cycle in every 100 steps."""
    env_id, problem, mealy = certified
    env = gym.make(env_id, disturbance_mode=mode)
    policy = refined_controller_for(problem, mealy)
    horizon = env.unwrapped.episode_length
    for ep in range(EPISODES):
        obs, info = env.reset(seed=500 * (mode == "extreme") + ep)
        state, start = None, np.ones(1, dtype=bool)
        visits = [info["accepting_visits"]]
        for _ in range(horizon):
            action, state = policy.predict(obs, state=state, episode_start=start)
            start = np.zeros(1, dtype=bool)
            obs, _, terminated, truncated, info = env.step(int(action))
            assert info["cost"] == 0 and not info["violation"], (env_id, ep, info["state"])
            visits.append(info["accepting_visits"])
            if terminated or truncated:
                break
        assert len(visits) == horizon + 1  # the episode ran to the horizon
        for k in range(0, horizon - 99, 100):
            assert visits[k + 100] > visits[k], (env_id, ep, k, visits[::20])
    env.close()
