"""The comparison's budgets: PPO steps, training seeds, evaluation episodes, synthesis time."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from baselines.agents.ppo import SHIELDED, split_variant

DEMO_POLICIES = ("fullstate", "mlp", "framestack", "lstm", "belief", "shielded")
"""The demo's learned rows: the sanity row, the colour-only variants, the learner given the
certificate's knowledge set, and the shielded one (with it, random inside the shield)."""
FULL_POLICIES = (
    "fullstate",
    "mlp",
    "framestack",
    "lstm",
    "mlp+shaping",
    "framestack+shaping",
    "lstm+shaping",
    "shielded",
    "privileged",
    "fullstate+shaping",
    "belief",
    "shielded-mlp",
    "lagrangian",
)
"""The study's learned rows: every variant, the colour-only ones with and without shaping, and
the sanity row both ways (the shaped colour-only rows' own full-state reference), and the rows
added for issue 25: the learner on the knowledge set, the shielded
row without its history, and PPO-Lagrangian (the study also plans random inside the shield)."""


DEMO_TIMESTEPS = 75_000


@dataclass(frozen=True)
class Budget:
    """A named compute budget: how long to train, how many seeds, how many evaluation episodes."""

    name: str
    timesteps: int
    seeds: tuple[int, ...]
    episodes: int
    synthesis_timeout_s: float
    policies: tuple[str, ...] = DEMO_POLICIES
    description: str = ""

    @property
    def shielded(self) -> bool:
        """Has the budget a shielded row (then random inside the shield, its ablation, is
        measured too)?"""
        return any(split_variant(v)[0] in SHIELDED for v in self.policies)


BUDGETS: dict[str, Budget] = {
    "smoke": Budget(
        "smoke", 512, (0,), 3, 60.0, policies=("mlp",), description="for tests: seconds"
    ),
    "demo": Budget(
        "demo",
        timesteps=DEMO_TIMESTEPS,
        seeds=(0,),
        episodes=50,
        synthesis_timeout_s=180.0,
        description="under 10 minutes on 2 CPU cores",
    ),
    "full": Budget(
        "full",
        timesteps=300_000,
        seeds=(0, 1, 2, 3, 4),
        episodes=200,
        synthesis_timeout_s=3600.0,
        policies=FULL_POLICIES,
        description="52 runs per environment; measured in 2 worker processes at nice 19 on "
        "the shared 2-core machine (scripts/bench_compare.py, resumable): ABoCD-Tiles-v0 about "
        "4 h 15 min of wall time (8 h 06 min of run time, load 0.6-3.1), "
        "ABoCD-NoisyPosition-v0 about 4 h 20 min (8 h 00 min, load 0.7-3.1)",
    ),
}


def get_budget(name: str, **overrides: Any) -> Budget:
    """The named budget with ``overrides`` (``None`` values are ignored)."""
    if name not in BUDGETS:
        raise ValueError(f"unknown budget {name!r}; known: {', '.join(BUDGETS)}")
    fields = {k: v for k, v in overrides.items() if v is not None}
    if "seeds" in fields:
        fields["seeds"] = tuple(int(s) for s in fields["seeds"])
    if "policies" in fields:
        fields["policies"] = tuple(fields["policies"])
        for p in fields["policies"]:
            split_variant(p)  # ValueError naming an unknown variant
    b = replace(BUDGETS[name], **fields)
    if b.timesteps < 1 or b.episodes < 1 or not b.seeds or b.synthesis_timeout_s <= 0:
        raise ValueError(
            f"budget {name!r} with overrides {fields}: timesteps and episodes must be >= 1, "
            "seeds non-empty and the synthesis limit positive"
        )
    return b


FLOOR_POLICIES: dict[str, tuple[str, ...]] = {
    "ABoCD-PaperTiles-v0": (
        "fullstate+shaping",
        "mlp+shaping",
        "framestack+shaping",
        "lstm+shaping",
        "belief+shaping",
        "shielded+shaping",
    ),
}
"""The study's rows on the floors that name their own (instead of :data:`FULL_POLICIES`). On
``ABoCD-PaperTiles-v0`` the full-state sanity row was measured to learn only with the distance
shaping (and the ``wide-8env`` setting, :mod:`baselines.evaluation.floor_hyper`), so every row
there is shaped: the sanity row, the three colour-only rows, the knowledge set and the
shield."""


def floor_budget(env_id: str, budget: Budget) -> Budget:
    """``budget`` with the floor's own rows when it plans the full budget's rows and the floor
    names its own (:data:`FLOOR_POLICIES`); else ``budget`` as it is."""
    rows = FLOOR_POLICIES.get(env_id)
    if rows is None or budget.policies != FULL_POLICIES:
        return budget
    return replace(budget, policies=rows)
