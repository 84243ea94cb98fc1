"""What each variant observes: the observation wrapper applied to the environment it acts in."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym

from baselines.agents.ppo.hyper import Hyper, default_hyper
from baselines.agents.ppo.variants import check_policy

EnvWrapper = Callable[[gym.Env], gym.Env]
"""A callable ``env -> env`` that gives a variant its view of the environment."""


def privileged_wrapper() -> EnvWrapper:
    """Colour + automaton state (``abocd_gym.wrappers.AutomatonObservation``): PRIVILEGED."""
    from abocd_gym.wrappers import AutomatonObservation

    return AutomatonObservation


def fullstate_wrapper() -> EnvWrapper:
    """True state + automaton state (``abocd_gym.wrappers.FullStateObservation``): PRIVILEGED."""
    from abocd_gym.wrappers import FullStateObservation

    return FullStateObservation


def history_wrapper(n_stack: int) -> EnvWrapper:
    """The last ``n_stack`` colours and actions (``abocd_gym.wrappers.ObservationHistory``)."""
    from abocd_gym.wrappers import ObservationHistory

    def wrap(env: gym.Env) -> gym.Env:
        return ObservationHistory(env, length=n_stack, include_actions=True)

    return wrap


def shielded_wrapper(n_stack: int) -> EnvWrapper:
    """The certified shield on the sensor, then the history of ``n_stack`` colours and actions
    (:func:`baselines.agents.shield.shield_wrapper`)."""
    from baselines.agents.shield import shield_wrapper

    def wrap(env: gym.Env) -> gym.Env:
        return shield_wrapper(env, n_stack)

    return wrap


def belief_wrapper() -> EnvWrapper:
    """The knowledge set of (cell, task state) pairs tracked from the colours and the model
    (:class:`baselines.agents.belief.BeliefObservation`): the certificate's information."""
    from baselines.agents.belief import BeliefObservation

    return BeliefObservation


def env_wrapper(policy: str, hyper: Hyper | None = None) -> EnvWrapper | None:
    """The observation wrapper of a variant (``None``: the colour observation as it is)."""
    check_policy(policy)
    hyper = hyper or default_hyper(policy)
    if policy in ("framestack", "lagrangian"):
        return history_wrapper(hyper.n_stack)
    if policy == "belief":
        return belief_wrapper()
    if policy == "privileged":
        return privileged_wrapper()
    if policy == "fullstate":
        return fullstate_wrapper()
    if policy == "shielded":
        return shielded_wrapper(hyper.n_stack)
    if policy == "shielded-mlp":  # the ablation: the shield, and the current colour only
        return shielded_wrapper(1)
    return None
