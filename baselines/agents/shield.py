"""The certified safety shield as a Gymnasium wrapper with an SB3-contrib action mask.

:class:`ShieldWrapper` builds (once per process and abstraction) the partial-observation safety
shield of :mod:`synthesis.shield` for ``G !obstacle`` on the environment's own control problem
(exact knowledge sets, or box hulls of them where the exact game is too large), re-checks it
with the independent :func:`synthesis.shield_check.check_shield` (a shield that fails the
check is never used), tracks the knowledge set online from the sensor readings and

- exposes ``action_masks()`` (the interface of ``sb3_contrib.MaskablePPO``): the inputs whose
  every successor knowledge set stays in the winning region;
- replaces an input outside the mask by the first allowed one (a post-posed shield, so that a
  policy that ignores the mask is safe too), and reports it in ``info["shield_override"]``.

The wrapper must sit directly on the sensor observation (below a frame stack).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from synthesis.controller.refinement import quantizer_for
from synthesis.problem import ControlProblem
from synthesis.shield import Shield, ShieldError, ShieldMonitor, build_shield
from synthesis.shield_check import check_shield

_CACHE: dict[str, Shield] = {}
"""Checked shields of this process, keyed by abstraction digest and unsafe proposition."""

EXACT_SETS = 150_000
"""Exact knowledge sets explored before the shield falls back to box hulls (``knowledge="auto"``
of :func:`synthesis.shield.build_shield`): Tiles-v0 needs 76,240 and NoisyPosition-v0 31,212, so
both keep their exact shields; PaperTiles-v0 does not close and gets the hull shield."""


def certified_shield(problem: ControlProblem, unsafe: str = "obstacle") -> Shield:
    """The checked shield of ``problem``, built once per process and abstraction
    (``ShieldError`` if it fails the independent check)."""
    from synthesis.abstraction.problem_abstraction import abstract_problem

    system = abstract_problem(problem)
    key = f"{system.digest()}:{unsafe}"
    if key not in _CACHE:
        shield = build_shield(system, unsafe, knowledge="auto", exact_sets=EXACT_SETS)
        verdict = check_shield(system, shield, exact=shield.representation == "exact")
        if not verdict.ok:
            raise ShieldError(f"the shield failed its independent check: {verdict.reason}")
        shield.stats["checked_sets"] = verdict.reachable_sets
        shield.stats["checked_pairs"] = verdict.checked_pairs
        _CACHE[key] = shield
    return _CACHE[key]


class ShieldWrapper(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Masks (and, if taken anyway, replaces) every input the certified shield forbids."""

    def __init__(self, env: gym.Env, unsafe: str = "obstacle") -> None:
        gym.utils.RecordConstructorArgs.__init__(self, unsafe=unsafe)
        gym.Wrapper.__init__(self, env)
        problem = env.unwrapped.control_problem
        self.shield = certified_shield(problem, unsafe)
        self.monitor = ShieldMonitor(self.shield)
        self._quantize = quantizer_for(problem)
        self.overrides = 0

    def action_masks(self) -> np.ndarray:
        """Bool mask over the inputs the shield allows now."""
        return self.monitor.allowed()

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Reset the environment and start the knowledge set from the first reading."""
        obs, info = self.env.reset(**kwargs)
        self.monitor.reset(self._quantize(obs))
        self.overrides = 0
        return obs, {**info, "shield_override": False}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Step with ``action``, or with the first allowed input when the mask forbids it."""
        a = int(np.asarray(action).reshape(()))
        mask = self.monitor.allowed()
        override = not (0 <= a < len(mask) and mask[a])
        if override:
            a = int(np.flatnonzero(mask)[0])
            self.overrides += 1
        obs, r, term, trunc, info = self.env.step(a)
        self.monitor.step(a, self._quantize(obs))
        return obs, r, term, trunc, {**info, "shield_override": override}


def shield_wrapper(env: gym.Env, n_stack: int = 8) -> gym.Env:
    """The ``shielded`` variant's view: the shield on the sensor, then the frame stack of the
    last ``n_stack`` colours and actions (the ``framestack`` variant's observation)."""
    from abocd_gym.wrappers import ObservationHistory

    return ObservationHistory(ShieldWrapper(env), length=n_stack, include_actions=True)


def find_shield(env: gym.Env) -> ShieldWrapper:
    """The :class:`ShieldWrapper` in ``env``'s wrapper chain (``ValueError`` if none)."""
    e: Any = env
    while isinstance(e, gym.Wrapper):
        if isinstance(e, ShieldWrapper):
            return e
        e = e.env
    raise ValueError("no ShieldWrapper in the environment's wrapper chain")
