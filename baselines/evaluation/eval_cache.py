"""Evaluation results cached on disk, keyed by the policy, the environment code and the harness."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from abocd_gym.fingerprint import env_fingerprint
from baselines.common.digests import config_hash
from baselines.evaluation.harness import Policy, evaluate
from baselines.evaluation.metrics import Trajectory


@dataclass(frozen=True)
class EvalSpec:
    """The seeded episodes every policy of a comparison is evaluated on: episode ``i`` starts
    from ``reset(seed=seed + i)`` of ``gym.make(env_id, **env_kwargs)``."""

    env_id: str
    episodes: int
    seed: int
    k_cycles: int
    env_kwargs: dict[str, Any] | None = None
    use_cache: bool = True


@dataclass(frozen=True)
class Evaluation:
    """One policy's evaluation: the harness summary (:meth:`EvalMetrics.summary`, JSON-ready)
    and the true positions of the recorded episodes."""

    summary: dict[str, Any]
    trajectories: list[Trajectory]


def cached_eval(
    cache: Path,
    key: dict[str, Any],
    policy_factory: Callable[[], Policy],
    spec: EvalSpec,
    *,
    record_positions: int,
    deterministic: bool = True,
    per_episode: bool = False,
) -> Evaluation:
    """The evaluation of the policy ``policy_factory()`` on ``spec``'s episodes, read from
    ``cache`` when ``key`` (with the environment's fingerprint, the harness id and the
    evaluation settings) matches, else computed and written there. ``per_episode``: the
    summary is :meth:`EvalMetrics.record_summary` (with ``sampling`` and the per-episode
    arrays), as a study record keeps it."""
    env_kwargs = spec.env_kwargs or {}
    full_key = {
        **key,
        "env_fingerprint": env_fingerprint(spec.env_id, env_kwargs),
        "harness": harness_digest(),
        "episodes": spec.episodes,
        "seed": spec.seed,
        "k_cycles": spec.k_cycles,
        "env_kwargs": env_kwargs,
        "record_positions": record_positions,
        "deterministic": deterministic,
        **({"per_episode": True} if per_episode else {}),
    }
    h = config_hash(full_key)
    if spec.use_cache and cache.exists():
        saved = json.loads(cache.read_text())
        if saved.get("hash") == h:
            return Evaluation(saved["summary"], saved["trajectories"])
    m = evaluate(
        policy_factory(),
        spec.env_id,
        episodes=spec.episodes,
        seed=spec.seed,
        k_cycles=spec.k_cycles,
        env_kwargs=spec.env_kwargs,
        record_positions=record_positions,
        deterministic=deterministic,
    )
    trajs = [r.positions for r in m.records if r.positions]
    cache.parent.mkdir(parents=True, exist_ok=True)
    summary = m.record_summary() if per_episode else m.summary()
    cache.write_text(json.dumps({"hash": h, "summary": summary, "trajectories": trajs}))
    return Evaluation(summary, trajs)


def harness_digest() -> str:
    """The evaluation code's id (:data:`baselines.evaluation.behaviour_ids.HARNESS_ID`):
    evaluations are recomputed when the harness or the PPO set-up behaves differently, not when
    the plots or the table change."""
    from baselines.evaluation.behaviour_ids import HARNESS_ID

    return HARNESS_ID


__all__ = ["EvalSpec", "Evaluation", "cached_eval", "harness_digest"]
