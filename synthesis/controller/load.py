"""Run a saved, certified controller on an environment: :func:`load_refined_controller`.

This module reads only attributes of the environment object (``unwrapped.control_problem``,
``spec.id``); it does not import Gymnasium.
"""

from __future__ import annotations

import dataclasses
import math
import os
from typing import Any

from synthesis.controller.file_format import ControllerFile, ControllerFileError, load_controller
from synthesis.controller.refinement import RefinedController, refined_controller_for

__all__ = ["load_refined_controller", "check_against_problem", "stored_abstraction"]

#: The keyword arguments of the abstraction a controller file may store, and their values.
ABSTRACTION_OPTIONS: dict[str, tuple[str, ...]] = {"observation_boundary": ("closed", "interior")}


def stored_abstraction(cf: ControllerFile) -> tuple[tuple[float, ...] | None, dict[str, Any]]:
    """``(eta, abstraction_options)`` stored in ``cf``, checked: ``ControllerFileError`` (one
    line, naming the field) for an edited or malformed field."""
    where = cf.path
    eta = cf.problem.get("eta")
    if eta is not None:
        ok = (
            isinstance(eta, list)
            and eta
            and all(
                isinstance(v, int | float)
                and not isinstance(v, bool)
                and math.isfinite(v)
                and v > 0
                for v in eta
            )
        )
        if not ok:
            raise ControllerFileError(
                f"{where}: problem.eta must be a list of positive finite numbers, got {eta!r}"
            )
        eta = tuple(float(v) for v in eta)
    options = cf.problem.get("abstraction_options")
    if options is None:
        options = {}
    if not isinstance(options, dict):
        raise ControllerFileError(
            f"{where}: problem.abstraction_options must be an object, got {options!r}"
        )
    for key, value in options.items():
        if key not in ABSTRACTION_OPTIONS:
            raise ControllerFileError(
                f"{where}: unknown problem.abstraction_options key {key!r}; known: "
                f"{', '.join(ABSTRACTION_OPTIONS)}"
            )
        if value not in ABSTRACTION_OPTIONS[key]:
            raise ControllerFileError(
                f"{where}: problem.abstraction_options.{key} = {value!r}; expected one of "
                f"{', '.join(ABSTRACTION_OPTIONS[key])}"
            )
    for key in ("env_id", "layout", "name"):
        value = cf.problem.get(key)
        if value is not None and not isinstance(value, str):
            raise ControllerFileError(f"{where}: problem.{key} must be a string, got {value!r}")
    kwargs = cf.problem.get("env_kwargs")
    if kwargs is not None and not isinstance(kwargs, dict):
        raise ControllerFileError(f"{where}: problem.env_kwargs must be an object, got {kwargs!r}")
    return eta, dict(options)


def _env_id(env: Any) -> str | None:
    spec = getattr(env, "spec", None) or getattr(getattr(env, "unwrapped", None), "spec", None)
    return getattr(spec, "id", None)


def check_against_problem(cf: ControllerFile, problem: Any, env_id: str | None = None) -> None:
    """``ControllerFileError`` when ``cf`` is visibly for another task than ``problem``.

    Compares the formula, the observation count, and the environment id when both are known.
    (The full check, rebuilding the abstraction and comparing digests, is ``abocd verify``.)
    """
    if cf.formula != problem.formula:
        raise ControllerFileError(
            f"{cf.path}: the controller is for formula {cf.formula!r}, but the environment's task "
            f"is {problem.formula!r}"
        )
    stored_name = cf.problem.get("name")
    if stored_name is not None and stored_name != problem.name:
        raise ControllerFileError(
            f"{cf.path}: the controller is for problem {stored_name!r}, the environment poses "
            f"{problem.name!r}"
        )
    stored_id = cf.problem.get("env_id")
    if env_id is not None and stored_id is not None and stored_id != env_id:
        raise ControllerFileError(
            f"{cf.path}: the controller was synthesized for {stored_id}, not for {env_id}"
        )
    n_obs = cf.problem.get("n_observations")
    sensor = problem.sensor
    if n_obs is not None and hasattr(sensor, "n_observations") and n_obs != sensor.n_observations:
        raise ControllerFileError(
            f"{cf.path}: the controller reads {n_obs} colours, the environment's sensor "
            f"{sensor.n_observations}"
        )


def load_refined_controller(
    path: str | os.PathLike[str],
    env: Any,
    *,
    check_digest: bool = True,
) -> RefinedController:
    """The Thm. 1 refinement of the controller saved at ``path``, for ``env``'s robot.

    The result has ``predict`` (Stable-Baselines3 signature), ``reset`` and ``act``. The
    environment's abstraction is rebuilt (with the eta stored in the file) and must have the
    file's digest, so a controller never runs on another floor, robot or sensor than the one it
    was certified for; this takes as long as the abstraction does. ``check_digest=False`` skips
    it (only the formula, problem name, environment id and observation count are compared):
    for a controller whose file was just checked against this very environment.
    """
    problem = getattr(getattr(env, "unwrapped", env), "control_problem", None)
    if problem is None:
        raise ControllerFileError(
            f"environment {env!r} has no control_problem; cannot run an ABoCD controller on it"
        )
    cf = load_controller(path)
    check_against_problem(cf, problem, _env_id(env))
    if check_digest:
        from synthesis.abstraction.problem_abstraction import abstract_problem

        eta, options = stored_abstraction(cf)
        checked = problem
        if eta is not None:
            if len(eta) != problem.state_dim:
                raise ControllerFileError(
                    f"{cf.path}: the controller's eta has {len(eta)} entries, the environment's "
                    f"state {problem.state_dim} dimensions"
                )
            checked = dataclasses.replace(problem, eta=eta)
        digest = abstract_problem(checked, **options).digest()
        if digest != cf.system_digest:
            raise ControllerFileError(
                f"{cf.path}: the controller was synthesized for abstraction {cf.system_digest}, "
                f"but this environment's abstraction is {digest}"
            )
    return refined_controller_for(problem, cf.controller, name=f"abocd:{os.path.basename(path)}")
