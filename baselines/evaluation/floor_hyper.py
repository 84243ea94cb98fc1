"""The PPO setting of each floor: the project's default, or a setting chosen for one floor.

``ABoCD-PaperTiles-v0`` is 4 x the area of ``ABoCD-Tiles-v0`` and its regions are farther
apart. With the project's setting (``sb3-default-4env-ent0.03``) the shaped full-state sanity
row learned there on 1 of 3 seeds; with ``wide-8env`` on 3 of 3 (``docs/ppo_sweep_issue25.json``,
300,000 steps). Every PPO and MaskablePPO row of that floor (colour-only, belief, shielded,
full state) gets the same setting, so the rows are compared at one budget and one setting.
Its gamma is 0.995, so the rows' distance shaping is discounted at 0.995 too
(:func:`baselines.agents.ppo.training_env_kwargs`); at the environments' 0.99, full-state
seeds 3 and 4 never completed a cycle, and discounted at 0.995 both learned.
RecurrentPPO keeps its own setting (:func:`baselines.agents.ppo.default_hyper`): it was never
swept.
"""

from __future__ import annotations

from baselines.agents.ppo import Hyper, check_policy, default_hyper, fit_rollout

FLOOR_SETTINGS: dict[str, str] = {"ABoCD-PaperTiles-v0": "wide-8env"}
"""The floors whose learned rows use a named sweep setting instead of the default."""

OWN_SETTING = ("lstm",)
"""The variants that keep their own setting on every floor."""


def floor_hyper(env_id: str, policy: str, timesteps: int | None = None) -> Hyper:
    """The hyperparameters of ``policy``'s study and comparison runs on ``env_id``."""
    setting = FLOOR_SETTINGS.get(env_id)
    if setting is None or policy in OWN_SETTING:
        return default_hyper(policy, timesteps)
    # the sweep package imports the study, which imports this module: import its settings late
    from baselines.evaluation.sweep.settings import hyper_of

    check_policy(policy)
    return fit_rollout(hyper_of(setting), timesteps)


__all__ = ["FLOOR_SETTINGS", "OWN_SETTING", "floor_hyper"]
