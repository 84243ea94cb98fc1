"""One evaluation harness for every policy: the certified controller, PPO variants, random.

Every policy is anything with the Stable-Baselines3 ``predict`` signature
``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``.
Episode ``i`` of an evaluation with seed ``s`` starts from ``env.reset(seed=s + i)``. The
environments draw the same number of random numbers on every step whatever the action, so all
policies evaluated with the same seed face the same start states and the same disturbance
realisations.

A policy may carry an ``env_wrapper`` attribute (a callable ``env -> env``): the harness applies
it on top of the base environment (a frame stack, the privileged automaton-state observation).
The metrics are always read from the base environment's ``info``, never from the wrapper.

Before each episode the harness calls the policy's ``seed_episode(seed)`` when it has one (the
random policies reseed their generator), and, for a sampled evaluation
(``deterministic=False``), its ``seed_sampling(seed)`` (a trained PPO model seeds torch), both
with the episode's seed: a sampled evaluation then repeats exactly. The metrics say which
(:attr:`~baselines.evaluation.metrics.EvalMetrics.sampling`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from abocd_gym.info import DEFAULT_K_CYCLES, accepting_visits, step_cost, step_violation
from baselines.agents.random import RandomPolicy
from baselines.evaluation.metrics import (
    SAMPLING_DETERMINISTIC,
    SAMPLING_SEEDED,
    SAMPLING_UNSEEDED,
    EpisodeRecord,
    EvalMetrics,
    metrics_from_records,
)

try:
    from synthesis.controller.refinement import ControllerError
except ImportError:  # pragma: no cover - the synthesizer is part of this project

    class ControllerError(ValueError):  # type: ignore[no-redef]
        """Stand-in when the synthesizer is not importable."""


EnvWrapper = Callable[[gym.Env], gym.Env]


class Policy(Protocol):
    """The SB3-style interface the harness drives."""

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]: ...


def _position(info: dict[str, Any], env: gym.Env) -> list[float] | None:
    """The true position for trajectory pictures (``info['true_state']``, else ``env.state``)."""
    x = info.get("true_state", info.get("state"))
    if x is None:
        x = getattr(env.unwrapped, "state", None)
    if x is None:
        return None
    x = np.asarray(x, dtype=float).ravel()
    return [float(x[0]), float(x[1])] if len(x) >= 2 else None


def make_eval_env(
    env_id: str, env_kwargs: dict[str, Any] | None = None, wrapper: EnvWrapper | None = None
) -> tuple[gym.Env, gym.Env]:
    """``(base, wrapped)``: the environment and the policy's view of it."""
    import abocd_gym  # noqa: F401  (registers the environments)

    base = gym.make(env_id, **(env_kwargs or {}))
    wrapped = wrapper(base) if wrapper is not None else base
    return base, wrapped


class _InfoTap(gym.Wrapper):
    """Keeps the base environment's last ``info`` (a wrapper above may rewrite it)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.last_info: dict[str, Any] = {}

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.last_info = info
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, r, term, trunc, info = self.env.step(action)
        self.last_info = info
        return obs, r, term, trunc, info


def _check_spaces(policy: Any, env: gym.Env, env_id: str) -> None:
    """A policy that declares its spaces (SB3 models do) must match the environment's."""
    for attr in ("action_space", "observation_space"):
        declared = getattr(getattr(policy, "model", policy), attr, None)
        if declared is None or isinstance(policy, RandomPolicy):
            continue
        actual = getattr(env, attr)
        if declared != actual:
            env.close()
            raise ValueError(
                f"the policy's {attr} {declared} does not match {env_id}'s {actual} "
                "(trained on another version or variant of the environment?)"
            )


def sampling_mode(policy: Any, deterministic: bool) -> str:
    """How an evaluation of ``policy`` chooses its actions: deterministic, sampled and seeded
    per episode (the policy has ``seed_sampling`` or reseeds itself in ``seed_episode``), or
    sampled from a generator nobody seeds."""
    if deterministic:
        return SAMPLING_DETERMINISTIC
    seeded = hasattr(policy, "seed_sampling") or hasattr(policy, "seed_episode")
    return SAMPLING_SEEDED if seeded else SAMPLING_UNSEEDED


def evaluate(
    policy: Policy,
    env_id: str,
    *,
    episodes: int = 50,
    seed: int = 0,
    k_cycles: int = DEFAULT_K_CYCLES,
    env_kwargs: dict[str, Any] | None = None,
    wrapper: EnvWrapper | None = None,
    deterministic: bool = True,
    record_positions: int = 0,
    max_steps: int | None = None,
) -> EvalMetrics:
    """Run ``policy`` for ``episodes`` seeded episodes (episode ``i``: ``reset(seed=seed + i)``).

    ``wrapper`` (default: the policy's ``env_wrapper`` attribute) turns the environment into the
    policy's view. ``record_positions`` keeps the true positions of the first that many episodes
    (for trajectory pictures). ``max_steps`` caps an episode when the environment has no time
    limit of its own.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    if k_cycles < 0:
        raise ValueError(f"k_cycles must be >= 0, got {k_cycles}")
    if wrapper is None:
        wrapper = getattr(policy, "env_wrapper", None)
    import abocd_gym  # noqa: F401

    tap = _InfoTap(gym.make(env_id, **(env_kwargs or {})))
    env = wrapper(tap) if wrapper is not None else tap
    _check_spaces(policy, env, env_id)
    t0 = time.perf_counter()
    try:
        records = [
            _episode(
                policy,
                env,
                tap,
                seed + i,
                k_cycles=k_cycles,
                deterministic=deterministic,
                keep_positions=i < record_positions,
                max_steps=max_steps,
            )
            for i in range(episodes)
        ]
    finally:
        env.close()
    return metrics_from_records(
        records,
        seed=seed,
        k_cycles=k_cycles,
        wall_time_s=time.perf_counter() - t0,
        sampling=sampling_mode(policy, deterministic),
    )


def _plain_action(action: Any, space: gym.Space) -> Any:
    """A 0-d array as its scalar, a one-element array as an ``int`` for a discrete space."""
    if isinstance(action, np.ndarray) and action.shape == ():
        return action.item()
    if (
        isinstance(action, np.ndarray)
        and action.size == 1
        and isinstance(space, gym.spaces.Discrete)
    ):
        return int(action.ravel()[0])
    return action


def _episode(
    policy: Policy,
    env: gym.Env,
    tap: _InfoTap,
    ep_seed: int,
    *,
    k_cycles: int,
    deterministic: bool,
    keep_positions: bool,
    max_steps: int | None,
) -> EpisodeRecord:
    """One episode from ``env.reset(seed=ep_seed)``; the metrics are read from ``tap``."""
    if hasattr(policy, "seed_episode"):
        policy.seed_episode(ep_seed)
    if not deterministic and hasattr(policy, "seed_sampling"):
        policy.seed_sampling(ep_seed)
    obs, _ = env.reset(seed=ep_seed)
    info = tap.last_info
    state = None
    start = np.ones((1,), dtype=bool)
    positions = [p] if keep_positions and (p := _position(info, tap)) is not None else []
    steps, ret, cost, viol, cycles, terminated = 0, 0.0, 0.0, 0, 0, False
    aborted: str | None = None
    first_violation: int | None = None
    while True:
        try:
            action, state = policy.predict(
                obs, state=state, episode_start=start, deterministic=deterministic
            )
        except ControllerError as err:
            # a certified controller met an observation its model never expects: the episode
            # fails (it is not satisfied) and the reason is kept
            aborted = str(err)
            break
        start = np.zeros((1,), dtype=bool)
        obs, r, term, trunc, _ = env.step(_plain_action(action, env.action_space))
        info = tap.last_info
        steps += 1
        ret += float(r)
        cost += step_cost(info)
        if step_violation(info):
            viol += 1
            first_violation = steps if first_violation is None else first_violation
        cycles = max(cycles, accepting_visits(info))
        if keep_positions and (p := _position(info, tap)) is not None:
            positions.append(p)
        if term or trunc or (max_steps is not None and steps >= max_steps):
            terminated = bool(term)
            break
    return EpisodeRecord(
        seed=ep_seed,
        steps=steps,
        ret=ret,
        cost=cost,
        violation_steps=viol,
        cycles=cycles,
        satisfied=viol == 0 and cycles >= k_cycles and aborted is None,
        terminated=terminated,
        aborted=aborted,
        positions=positions if keep_positions else None,
        first_violation_step=first_violation,
    )


__all__ = ["EnvWrapper", "Policy", "evaluate", "make_eval_env", "sampling_mode"]
