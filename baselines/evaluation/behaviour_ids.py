"""Behaviour ids: what a study record's digest says about the code that produced it.

A study record's digest (:func:`baselines.evaluation.study.digest.run_config`) names the evaluation
code, the PPO set-up and the safety shield through two ids. Until d01eb9c they were SHA-256
digests of source files (``baselines/harness.py`` and ``baselines/ppo.py``;
``baselines/shield.py``, ``synthesis/shield.py`` and ``synthesis/shield_check.py``), so that
moving or reformatting a file made every record stale without changing one result. The ids now
stand for behaviour, and each comes with probes: seeded computations whose SHA-256 changes when
the code behaves differently (the evaluation of a random and of the certified policy, the PPO
runs' configuration, model and wrapped observations, the shield's masks along seeded episodes).
The ids keep the values those digests had at d01eb9c, so the records made then stay valid.

``tests/test_behaviour_ids.py`` runs the probes. When one differs from :data:`PROBES`, the
behaviour changed: give the id it pins a new value (the records it covers go stale and rerun)
and :data:`PROBES` the new probe digest. The probes are a sample: a change that shows only in
situations they never reach goes unnoticed (the environment fingerprint has the same limit).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

HARNESS_ID = "e1e60fec79ea444e"
"""The evaluation harness and the PPO set-up (was the digest of ``harness.py`` + ``ppo.py``)."""
SHIELD_ID = "c14b269792ba7b0c"
"""The safety shield and its check (was the digest of the three shield modules)."""

PROBES: dict[str, str] = {
    "harness": "390854c3bf0b9a11",
    "training": "80ca2c535d83135d",
    "shield": "0e3417b7edbdefee",
    "training-added": "7d780137216dbcfd",
}
"""The probes' digests at the ids above: ``harness`` and ``training`` pin :data:`HARNESS_ID`,
``shield`` pins :data:`SHIELD_ID`. ``training-added`` covers the variants added after d01eb9c
(:data:`ADDED_POLICIES`): their training configurations name their own versions (the belief
encoding, the Lagrangian settings), so when it changes, change those and this digest."""
PROBED_POLICIES = ("mlp", "framestack", "lstm", "privileged", "fullstate")
"""The variants :data:`HARNESS_ID`'s training probe covers: those of the records of d01eb9c
(``shielded`` is covered by the shield probe)."""
ADDED_POLICIES = ("belief", "lagrangian")
"""Variants added since, probed apart so that adding them left the records of d01eb9c valid
(``shielded-mlp`` is the shielded variant's wrapper with a history of one)."""

PROBE_ENV = "ABoCD-Tiles-v0"
TRAINING_ENV = "ABoCD-PointTiles-v0"
_CONTROLLER = (
    Path(__file__).resolve().parents[2] / "docs/study/ABoCD-Tiles-v0/certified-controller.json"
)


def _digest(value: Any) -> str:
    blob = json.dumps(value, sort_keys=True, default=_plain).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def _plain(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    if dataclasses.is_dataclass(o) and not isinstance(o, type):
        return dataclasses.asdict(o)
    return repr(o)


def _metrics(m: Any) -> dict[str, Any]:
    d = m.to_dict(with_records=True)
    d.pop("wall_time_s")
    return d


def harness_probe() -> str:
    """The harness on seeded episodes: a random policy (deterministic and sampled calls), the
    committed certified controller of ``ABoCD-Tiles-v0``, and the interval helpers."""
    import gymnasium as gym

    import abocd_gym  # noqa: F401
    from baselines.agents.certified import load_certified
    from baselines.agents.random import RandomPolicy
    from baselines.evaluation.aggregate import aggregate
    from baselines.evaluation.harness import evaluate
    from baselines.evaluation.intervals import t_interval, wilson_interval

    env = gym.make(PROBE_ENV)
    space = env.action_space
    env.close()
    out: dict[str, Any] = {}
    random = evaluate(RandomPolicy(space, seed=3), PROBE_ENV, episodes=4, seed=50)
    out["random"] = _metrics(random)
    sampled = evaluate(
        RandomPolicy(space, seed=4), PROBE_ENV, episodes=2, seed=60, deterministic=False
    )
    out["sampled"] = _metrics(sampled)
    certified = load_certified(_CONTROLLER, PROBE_ENV)
    cert = evaluate(certified, PROBE_ENV, episodes=2, seed=70, record_positions=1)
    out["certified"] = _metrics(cert)
    out["aggregate"] = aggregate([random, sampled, cert]).to_dict()
    out["wilson"] = [wilson_interval(k, 20) for k in (0, 7, 20)]
    out["t"] = [t_interval(v) for v in ([1.0], [0.2, 0.4, 0.9], [0.0, 1.0, 1.0, 0.5])]
    return _digest(out)


def training_probe(tmp: Path, policies: tuple[str, ...] = PROBED_POLICIES) -> str:
    """The set-up of every PPO variant in ``policies``: its training configuration, its wrapped
    observations along a seeded episode, and a two-rollout training run (the model's classes,
    hyperparameters, spaces and parameter shapes; the summary's counts). Parameter values are
    left out: they depend on the processor's floating-point kernels."""
    import gymnasium as gym

    import abocd_gym  # noqa: F401
    from baselines.agents.ppo import (
        Hyper,
        default_hyper,
        env_wrapper,
        load_learned,
        train_ppo,
        training_config,
    )

    out: dict[str, Any] = {}
    for policy in policies:
        entry: dict[str, Any] = {
            "config": training_config(TRAINING_ENV, policy, 300_000, 1),
            "default_hyper": default_hyper(policy).to_dict(),
        }
        env = gym.make(TRAINING_ENV)
        wrap = env_wrapper(policy)
        env = wrap(env) if wrap is not None else env
        obs, _ = env.reset(seed=5)
        rng = np.random.default_rng(9)
        seen = [obs]
        for _ in range(40):
            obs, *_ = env.step(int(rng.integers(env.action_space.n)))
            seen.append(obs)
        entry["observations"] = _digest(seen)
        env.close()
        hyper = dataclasses.replace(
            default_hyper(policy), n_envs=2, n_steps=16, batch_size=16, n_epochs=1
        )
        res = train_ppo(
            TRAINING_ENV, policy, 64, 2, tmp / policy, progress=False, hyper=hyper, use_cache=False
        )
        learned = load_learned(res.model_path, trust=True)
        model = learned.model
        entry["model"] = {
            "class": type(model).__name__,
            "policy": type(model.policy).__name__,
            "repr": repr(model.policy),
            "spaces": [repr(model.observation_space), repr(model.action_space)],
            "hyper": [
                model.n_steps,
                model.batch_size,
                model.n_epochs,
                model.gamma,
                model.gae_lambda,
                model.ent_coef,
                model.vf_coef,
                model.max_grad_norm,
                float(model.learning_rate) if not callable(model.learning_rate) else "schedule",
            ],
            "shapes": {k: list(v.shape) for k, v in model.policy.state_dict().items()},
        }
        config = {k: v for k, v in res.config.items() if k not in ("versions",)}
        entry["trained_config"] = config
        entry["summary"] = {"timesteps": res.summary.timesteps}
        out[policy] = entry
        assert isinstance(hyper, Hyper)
    return _digest(out)


def shield_probe() -> str:
    """The shielded view of ``ABoCD-Tiles-v0`` along seeded episodes: every mask, override,
    observation and knowledge-set size, under actions drawn at random (forbidden ones too)."""
    import gymnasium as gym

    import abocd_gym  # noqa: F401
    from baselines.agents.shield import find_shield, shield_wrapper

    env = shield_wrapper(gym.make(PROBE_ENV))
    shield = find_shield(env)
    rng = np.random.default_rng(11)
    stats = shield.shield.stats
    out: list[Any] = [{k: v for k, v in stats.items() if not str(k).endswith("seconds")}]
    for seed in (1, 2):
        obs, info = env.reset(seed=seed)
        trace: list[Any] = [obs]
        for _ in range(120):
            mask = shield.action_masks()
            a = int(rng.integers(len(mask)))
            obs, r, term, trunc, info = env.step(a)
            trace.append([mask, a, obs, r, term, info["shield_override"]])
            if term or trunc:
                break
        out.append(trace)
    env.close()
    return _digest(out)


def probe_all(tmp: Path) -> dict[str, str]:
    """Every probe's digest (``tmp``: a scratch directory for the training probe)."""
    return {
        "harness": harness_probe(),
        "training": training_probe(tmp),
        "shield": shield_probe(),
        "training-added": training_probe(tmp / "added", ADDED_POLICIES),
    }
