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


def training_env_kwargs(variant: str, env_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The training environment's keyword arguments of ``variant`` (shaping added if shaped);
    evaluation always uses ``env_kwargs`` as given."""
    policy, shaped = split_variant(variant)
    out = dict(env_kwargs or {})
    if policy == "lagrangian":
        out.update(COST_MODE)
    if shaped:
        out.setdefault("distance_shaping", DISTANCE_SHAPING)
    return out
