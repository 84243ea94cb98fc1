"""The PPO variants: their names, which see more than colours, and the shaped comparison rows."""

from __future__ import annotations

from typing import Any

POLICIES = (
    "mlp",
    "framestack",
    "lstm",
    "shielded",
    "shielded-mlp",
    "belief",
    "lagrangian",
    "privileged",
    "fullstate",
)
"""Every PPO variant; ``privileged`` and ``fullstate`` see more than colours (not fair
competitors: ``fullstate`` is the sanity row). ``belief`` sees the knowledge set tracked from
the colours and the model (:mod:`baselines.agents.belief`), the certified controller's
information; ``shielded-mlp`` is the shielded variant without the history (an ablation);
``lagrangian`` is PPO-Lagrangian on the colour history, trained in the cost mode."""
FAIR_POLICIES = ("mlp", "framestack", "lstm")
"""The unshielded variants on the colour-only observation, the certified controller's
information."""
PRIVILEGED = frozenset({"privileged", "fullstate"})
"""Variants that see the automaton state (and ``fullstate`` the true state): never fair."""
MASKED = frozenset({"shielded", "shielded-mlp"})
"""Variants trained with MaskablePPO (the action mask is the shield's)."""
SHIELDED = MASKED
"""Variants that act inside the certified shield (their records name the shield's id)."""
COST_MODE = {"terminate_on_violation": False, "violation_penalty": 0.0}
"""The training environment of ``lagrangian``: the Safety-Gymnasium convention, a violation
costs (``info["cost"]``) and the episode goes on; the penalty is the Lagrange multiplier's."""

SHAPED = "+shaping"
"""Suffix of a comparison variant trained with distance shaping (e.g. ``mlp+shaping``)."""
DISTANCE_SHAPING = 1.0
"""The ``distance_shaping`` coefficient of the shaped variants' training environment."""
ENV_SHAPING_GAMMA = 0.99
"""The environments' default ``shaping_gamma``: the discount of their potential-based shaping."""


def check_policy(policy: str) -> None:
    """Raise ``ValueError`` naming the known variants when ``policy`` is not one of them."""
    if policy not in POLICIES:
        raise ValueError(f"unknown PPO policy {policy!r}; known: {', '.join(POLICIES)}")


def split_variant(variant: str) -> tuple[str, bool]:
    """``(policy, shaped)`` of a comparison variant name (``ValueError`` if unknown)."""
    policy, shaped = (
        (variant[: -len(SHAPED)], True) if variant.endswith(SHAPED) else (variant, False)
    )
    check_policy(policy)
    return policy, shaped


def training_env_kwargs(
    variant: str, env_kwargs: dict[str, Any] | None, gamma: float = ENV_SHAPING_GAMMA
) -> dict[str, Any]:
    """The training environment's keyword arguments of ``variant`` (shaping added if shaped);
    evaluation always uses ``env_kwargs`` as given.

    ``gamma`` is the learner's discount. Potential-based shaping leaves the optimal policies
    unchanged only when its discount is the learner's (Ng, Harada and Russell 1999): with a
    smaller one, each step pays ``(shaping_gamma - gamma) * phi``, a penalty for standing near
    the goal. So a shaped environment gets ``shaping_gamma = gamma`` unless ``env_kwargs`` names
    one; it is added only where it differs from the environments' default, so the keyword
    arguments (and the records hashed on them) of learners with the default discount stay as
    they were."""
    policy, shaped = split_variant(variant)
    out = dict(env_kwargs or {})
    if policy == "lagrangian":
        out.update(COST_MODE)
    if shaped:
        out.setdefault("distance_shaping", DISTANCE_SHAPING)
    return shaping_discounted_at(out, gamma)


def turns_shaping_on(env_kwargs: dict[str, Any]) -> bool:
    """Whether ``env_kwargs`` turn on a shaping that ``shaping_gamma`` discounts (distance or
    automaton-distance shaping)."""
    return bool(env_kwargs.get("distance_shaping") or env_kwargs.get("shaping"))


def shaping_discounted_at(env_kwargs: dict[str, Any], gamma: float) -> dict[str, Any]:
    """``env_kwargs`` with ``shaping_gamma = gamma`` when they turn a shaping on, name no
    ``shaping_gamma`` and ``gamma`` is not the environments' default (see
    :func:`training_env_kwargs`); else ``env_kwargs`` unchanged."""
    if (
        not turns_shaping_on(env_kwargs)
        or gamma == ENV_SHAPING_GAMMA
        or "shaping_gamma" in env_kwargs
    ):
        return env_kwargs
    return {**env_kwargs, "shaping_gamma": gamma}
