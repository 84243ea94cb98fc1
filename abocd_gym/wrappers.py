"""Observation modes as wrappers (the raw environment stays minimal, MiniGrid-style).

- ``sensor`` (alias ``colour``), no wrapper: the sensor reading (tile colour or noisy
  position). Reveals nothing more: the real task.
- ``automaton``, :class:`AutomatonObservation`: ``{"observation", "automaton"}``. Reveals the
  task monitor's state (which target is due, whether the task is lost), computed from the
  hidden true state.
- ``history``, :class:`ObservationHistory`: the last ``length`` readings and actions. Reveals
  nothing new, only memory of the agent's own past (a finite-memory policy).
- ``full_state``, :class:`FullStateObservation`: the true continuous state and the monitor
  state. Reveals everything (debugging only: the task becomes fully observed).

:func:`make_observation_wrapper` applies a mode by name.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

OBSERVATION_MODES = ("sensor", "automaton", "history", "full_state")


def _n_automaton_states(env: gym.Env) -> int:
    return int(env.unwrapped.task.n_states)


class AutomatonObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Adds the task monitor's state: ``Dict(observation=<sensor>, automaton=Discrete(n_q))``.

    Reveals the automaton state, which is computed from the true (hidden) state: the agent
    learns which target is due and when it has touched an obstacle, but not where it is.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        self.observation_space = spaces.Dict(
            {
                "observation": env.observation_space,
                "automaton": spaces.Discrete(_n_automaton_states(env)),
            }
        )

    def observation(self, observation: Any) -> dict[str, Any]:
        return {
            "observation": observation,
            "automaton": int(self.env.unwrapped.automaton_state),
        }


class ObservationHistory(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """The last ``length`` observations (and, with ``include_actions``, the actions that led to
    them), oldest first; slots before the start are padded.

    Discrete sensors give ``MultiDiscrete``: ``length`` readings in ``0..n`` (``n`` = padding)
    followed by ``length`` actions in ``0..n_actions`` (``n_actions`` = padding / no action yet).
    Box sensors give a flat ``Box``: ``length`` readings (padding: the first reading repeated)
    followed by ``length`` one-hot action vectors. Reveals nothing the agent could not
    remember itself.
    """

    def __init__(self, env: gym.Env, length: int = 8, include_actions: bool = True) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, length=length, include_actions=include_actions
        )
        gym.Wrapper.__init__(self, env)
        if length < 1:
            raise ValueError(f"history length must be >= 1, got {length}")
        if not isinstance(env.action_space, spaces.Discrete):
            raise ValueError("ObservationHistory needs a Discrete action space")
        self.length = int(length)
        self.include_actions = bool(include_actions)
        self.n_actions = int(env.action_space.n)
        base = env.observation_space
        self._discrete = isinstance(base, spaces.Discrete)
        k = self.length
        if self._discrete:
            n = int(base.n)
            nvec = [n + 1] * k + ([self.n_actions + 1] * k if include_actions else [])
            self.observation_space = spaces.MultiDiscrete(np.asarray(nvec, dtype=np.int64))
        elif isinstance(base, spaces.Box) and len(base.shape) == 1:
            d = base.shape[0]
            low = np.concatenate(
                [np.tile(base.low, k), np.zeros(k * self.n_actions if include_actions else 0)]
            )
            high = np.concatenate(
                [np.tile(base.high, k), np.ones(k * self.n_actions if include_actions else 0)]
            )
            self._dim = d
            self.observation_space = spaces.Box(
                low.astype(np.float32), high.astype(np.float32), dtype=np.float32
            )
        else:
            raise ValueError(f"ObservationHistory does not support {base}")
        self._obs: list[Any] = []
        self._acts: list[int] = []

    def _stack(self) -> np.ndarray:
        k = self.length
        obs = self._obs[-k:]
        acts = self._acts[-k:]
        if self._discrete:
            pad_o = int(self.env.observation_space.n)
            o = [pad_o] * (k - len(obs)) + [int(v) for v in obs]
            if not self.include_actions:
                return np.asarray(o, dtype=np.int64)
            a = [self.n_actions] * (k - len(acts)) + acts
            return np.asarray(o + a, dtype=np.int64)
        first = obs[0]
        o = [first] * (k - len(obs)) + list(obs)
        parts = [np.concatenate(o)]
        if self.include_actions:
            onehot = np.zeros((k, self.n_actions))
            for i, a in enumerate(acts):
                onehot[k - len(acts) + i, a] = 1.0
            parts.append(onehot.ravel())
        return np.concatenate(parts).astype(np.float32)

    def reset(self, **kwargs: Any):
        obs, info = self.env.reset(**kwargs)
        self._obs = [obs]
        self._acts = []
        return self._stack(), info

    def step(self, action: Any):
        obs, r, term, trunc, info = self.env.step(action)
        self._obs = (self._obs + [obs])[-self.length :]
        self._acts = (self._acts + [int(action)])[-self.length :]
        return self._stack(), r, term, trunc, info


class FullStateObservation(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Debugging only: the true continuous state followed by a one-hot of the monitor state.

    A flat float32 ``Box``; the heading (unicycle) is given as ``cos, sin``. Reveals everything,
    so the task is fully observed and memoryless policies suffice -- useful to tell a learning
    failure from a partial-observability failure.
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.ObservationWrapper.__init__(self, env)
        base = env.unwrapped
        self._nq = _n_automaton_states(env)
        lo = np.asarray(base.layout.arena.lo, dtype=float)
        hi = np.asarray(base.layout.arena.hi, dtype=float)
        margin = 1.0
        low = list(lo - margin)
        high = list(hi + margin)
        self._heading = base.dynamics.state_dim == 3
        if self._heading:
            low += [-1.0, -1.0]
            high += [1.0, 1.0]
        low += [0.0] * self._nq
        high += [1.0] * self._nq
        self._low = np.asarray(low, dtype=np.float32)
        self._high = np.asarray(high, dtype=np.float32)
        self.observation_space = spaces.Box(self._low, self._high, dtype=np.float32)

    def observation(self, observation: Any) -> np.ndarray:
        base = self.env.unwrapped
        s = base.state
        parts = [s[:2]]
        if self._heading:
            parts.append(np.array([np.cos(s[2]), np.sin(s[2])]))
        onehot = np.zeros(self._nq)
        onehot[int(base.automaton_state)] = 1.0
        parts.append(onehot)
        out = np.concatenate(parts).astype(np.float32)
        return np.clip(out, self._low, self._high)


def make_observation_wrapper(env: gym.Env, mode: str = "sensor", **kwargs: Any) -> gym.Env:
    """Wrap ``env`` for observation ``mode`` (one of :data:`OBSERVATION_MODES`; ``"colour"`` is
    an alias of ``"sensor"``, the raw environment)."""
    if mode in ("sensor", "colour"):
        return env
    if mode == "automaton":
        return AutomatonObservation(env)
    if mode == "history":
        return ObservationHistory(env, **kwargs)
    if mode == "full_state":
        return FullStateObservation(env)
    raise ValueError(f"unknown observation mode {mode!r}; known: {', '.join(OBSERVATION_MODES)}")
