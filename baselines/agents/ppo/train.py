"""Train one PPO variant and write its artefacts (:mod:`baselines.agents.ppo.artefacts`)."""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from abocd_gym.info import DEFAULT_K_CYCLES
from baselines.agents.ppo.algorithms import algorithm_class, policy_network
from baselines.agents.ppo.artefacts import MODEL_FILE, TrainResult, cached_run, write_run
from baselines.agents.ppo.config import training_config
from baselines.agents.ppo.hyper import Hyper, default_hyper
from baselines.agents.ppo.lagrangian import LagrangianSettings, Multiplier
from baselines.agents.ppo.observations import env_wrapper
from baselines.agents.ppo.training_log import TrainingSummary
from baselines.agents.ppo.variants import check_policy, shaping_discounted_at, turns_shaping_on


def train_ppo(
    env_id: str,
    policy: str,
    timesteps: int,
    seed: int,
    out_dir: str | Path,
    env_kwargs: dict[str, Any] | None = None,
    progress: bool = True,
    *,
    hyper: Hyper | None = None,
    k_cycles: int = DEFAULT_K_CYCLES,
    checkpoint_every: int | None = None,
    use_cache: bool = True,
    verbose: int = 0,
    progress_hook: Callable[[int], None] | None = None,
    lagrangian: LagrangianSettings | None = None,
) -> TrainResult:
    """Train one PPO variant and write its artefacts to ``out_dir``.

    With ``use_cache`` a finished run with the same configuration hash in ``out_dir`` is reused
    (nothing is trained). ``progress_hook(timesteps)`` is called after every rollout (for a
    progress display in another process). Training runs on the CPU with one torch thread.
    ``lagrangian``: the multiplier's settings of the ``lagrangian`` variant (the defaults if
    ``None``), which trains on the reward penalised by the multiplier and writes
    ``lagrangian_log.csv`` (:mod:`~baselines.agents.ppo.lagrangian`); its cost-mode training
    environment comes, as every variant's, with ``env_kwargs`` (``training_env_kwargs``).
    """
    check_policy(policy)
    if timesteps < 1:
        raise ValueError(f"timesteps must be >= 1, got {timesteps}")
    import torch
    from stable_baselines3.common.env_util import make_vec_env

    import abocd_gym  # noqa: F401  (registers the environments)
    from baselines.agents.ppo.callbacks import TrainingLogCallback, checkpoints

    hyper = hyper or default_hyper(policy, timesteps)
    env_kwargs = _shaping_at_learner_discount(env_kwargs, hyper.gamma)
    if policy == "lagrangian":
        lagrangian = lagrangian or LagrangianSettings()
    config = training_config(
        env_id, policy, timesteps, seed, env_kwargs, hyper, k_cycles, lagrangian
    )
    if use_cache and (hit := cached_run(out_dir, config)) is not None:
        return hit
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    venv = make_vec_env(
        env_id,
        n_envs=hyper.n_envs,
        seed=seed,
        env_kwargs=env_kwargs or {},
        wrapper_class=env_wrapper(policy, hyper),
    )
    multiplier = None
    if lagrangian is not None:
        from baselines.agents.ppo.cost_penalty import CostPenalty

        multiplier = Multiplier(lagrangian)
        venv = CostPenalty(venv, multiplier)
    network, policy_kwargs = policy_network(policy, hyper)
    model = algorithm_class(policy)(
        network,
        venv,
        policy_kwargs=policy_kwargs,
        n_steps=hyper.n_steps,
        batch_size=hyper.batch_size,
        n_epochs=hyper.n_epochs,
        learning_rate=hyper.learning_rate,
        gamma=hyper.gamma,
        gae_lambda=hyper.gae_lambda,
        ent_coef=hyper.ent_coef,
        seed=seed,
        verbose=verbose,
        device="cpu",
    )
    every = checkpoint_every or max(timesteps // 4, hyper.n_envs * hyper.n_steps)
    log = TrainingLogCallback(out, k_cycles, progress_hook)
    callbacks: list[Any] = [log]
    if multiplier is not None:
        from baselines.agents.ppo.callbacks import LagrangianCallback

        callbacks.append(LagrangianCallback(out, multiplier, log))  # reads the log's episodes
    t0 = time.perf_counter()
    model.learn(
        total_timesteps=timesteps,
        callback=[*callbacks, checkpoints(out, every, hyper.n_envs)],
        progress_bar=progress,
    )
    wall = time.perf_counter() - t0
    model.save(out / MODEL_FILE)
    venv.close()
    summary = TrainingSummary.of(log.episodes, model.num_timesteps, wall)
    return write_run(out, config, summary)


def _shaping_at_learner_discount(
    env_kwargs: dict[str, Any] | None, gamma: float
) -> dict[str, Any] | None:
    """``env_kwargs`` with the shaping discounted at the learner's ``gamma`` (it is hashed into
    the run's configuration); a warning where they name another discount for a shaping."""
    if not env_kwargs:
        return env_kwargs
    named = env_kwargs.get("shaping_gamma")
    if turns_shaping_on(env_kwargs) and named is not None and named != gamma:
        warnings.warn(
            f"shaping_gamma={named} differs from the learner's gamma={gamma}: the shaping is "
            "then not potential-based for this learner (it pays (shaping_gamma - gamma) * phi "
            "every step) and can change which policies are optimal",
            stacklevel=3,
        )
    return shaping_discounted_at(env_kwargs, gamma)
