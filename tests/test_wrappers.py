"""Observation-mode wrappers: spaces, contents, checkers, and the mode registry."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

import abocd_gym
from abocd_gym.wrappers import (
    OBSERVATION_MODES,
    AutomatonObservation,
    FullStateObservation,
    ObservationHistory,
    make_observation_wrapper,
)

IDS = sorted(abocd_gym.ENV_IDS)


def make(env_id: str, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kw)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("mode", OBSERVATION_MODES)
def test_modes_pass_the_checkers(env_id: str, mode: str) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = make_observation_wrapper(make(env_id), mode)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=False)


def test_automaton_observation_reveals_the_monitor_state() -> None:
    env = AutomatonObservation(make("ABoCD-PointTiles-v0"))
    assert isinstance(env.observation_space, spaces.Dict)
    obs, info = env.reset(seed=0)
    assert obs["automaton"] == info["automaton_state"]
    for k in range(6):
        obs, *_, info = env.step(k % 4)
        assert obs["automaton"] == info["automaton_state"]
        assert obs["observation"] in env.unwrapped.observation_space


def test_history_of_discrete_readings_and_actions() -> None:
    env = ObservationHistory(make("ABoCD-PointTiles-v0"), length=3)
    n_obs, n_act = 5, 4
    assert env.observation_space.nvec.tolist() == [n_obs + 1] * 3 + [n_act + 1] * 3
    obs, info = env.reset(seed=0)
    first = env.unwrapped._colour
    assert obs.tolist() == [n_obs, n_obs, first, n_act, n_act, n_act]
    seen = [first]
    for a in (1, 3, 3, 1):
        obs, *_ = env.step(a)
        seen.append(env.unwrapped._colour)
    assert obs[:3].tolist() == seen[-3:]
    assert obs[3:].tolist() == [3, 3, 1]
    short = ObservationHistory(make("ABoCD-PointTiles-v0"), length=2, include_actions=False)
    assert short.observation_space.nvec.tolist() == [6, 6]


def test_history_of_noisy_positions() -> None:
    env = ObservationHistory(make("ABoCD-NoisyPosition-v0"), length=4)
    assert env.observation_space.shape == (4 * 2 + 4 * 3,)
    obs, _ = env.reset(seed=0)
    assert np.allclose(obs[0:2], obs[6:8]) and not obs[8:].any()
    obs, *_ = env.step(2)
    assert obs[8 + 3 * 3 + 2] == 1.0 and obs[8:].sum() == 1.0
    assert obs in env.observation_space


def test_full_state_reveals_everything() -> None:
    env = FullStateObservation(make("ABoCD-Tiles-v0"))
    nq = env.unwrapped.task.n_states
    assert env.observation_space.shape == (4 + nq,)
    obs, info = env.reset(seed=0)
    s = info["state"]
    assert np.allclose(obs[:4], [s[0], s[1], np.cos(s[2]), np.sin(s[2])], atol=1e-6)
    assert obs[4 + info["automaton_state"]] == 1.0 and obs[4:].sum() == 1.0
    pt = FullStateObservation(make("ABoCD-PointTiles-v0"))
    assert pt.observation_space.shape == (2 + pt.unwrapped.task.n_states,)


def test_unknown_mode_and_bad_arguments() -> None:
    env = make("ABoCD-PointTiles-v0")
    assert make_observation_wrapper(env, "colour") is env
    assert make_observation_wrapper(env, "sensor") is env
    with pytest.raises(ValueError, match="unknown observation mode 'pixels'"):
        make_observation_wrapper(env, "pixels")
    with pytest.raises(ValueError, match="history length"):
        ObservationHistory(env, length=0)
