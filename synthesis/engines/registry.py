"""The registry of output-feedback synthesis engines, selectable by name (``--engine``)."""

from __future__ import annotations

import importlib
from collections.abc import Callable

from synthesis.engines.result import SynthesisResult
from synthesis.finite_system import FiniteSystem

# name -> "module:function"; each function is
#   solve(system: FiniteSystem, formula: str, *, timeout: float | None = None,
#         progress: bool = False, **options) -> SynthesisResult
ENGINES: dict[str, str] = {
    "sat": "synthesis.engines.bounded.solve:solve",
    "knowledge": "synthesis.engines.knowledge.solve:solve",
}
DEFAULT_ENGINE = "knowledge"  # fastest on every environment of the suite (README, engines)


def get_engine(name: str) -> Callable[..., SynthesisResult]:
    """The ``solve`` function of engine ``name``; ``ValueError`` naming the known engines."""
    if name not in ENGINES:
        raise ValueError(f"unknown synthesis engine {name!r}; known: {', '.join(sorted(ENGINES))}")
    module, func = ENGINES[name].split(":")
    return getattr(importlib.import_module(module), func)


def synthesize(
    system: FiniteSystem,
    formula: str,
    *,
    engine: str = DEFAULT_ENGINE,
    timeout: float | None = None,
    progress: bool = False,
    **options: object,
) -> SynthesisResult:
    """Synthesize an output-feedback controller for ``system`` and the LTL ``formula``."""
    result = get_engine(engine)(system, formula, timeout=timeout, progress=progress, **options)
    result.report.setdefault("engine", engine)
    return result
