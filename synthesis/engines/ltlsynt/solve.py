"""Plain LTL realizability (SYNTCOMP style): :func:`ltlsynt`, dispatching to an engine."""

from __future__ import annotations

from collections.abc import Sequence

from synthesis.engines.bounded.encoder import DEFAULT_SOLVER
from synthesis.engines.ltlsynt.bounded import ltlsynt_bounded
from synthesis.engines.ltlsynt.knowledge import ltlsynt_knowledge
from synthesis.engines.ltlsynt.partition import check_partition
from synthesis.engines.result import SynthesisResult

__all__ = ["LTL_ENGINES", "ltlsynt"]

LTL_ENGINES = ("sat", "knowledge")
"""``sat``: bounded synthesis of both the system and the dual environment; ``knowledge``: the
exact game engine (deterministic Buchi breakpoint game, else a deterministic parity game)."""


def ltlsynt(
    formula: str,
    ins: Sequence[str],
    outs: Sequence[str],
    *,
    engine: str = "sat",
    timeout: float | None = None,
    max_states: int = 64,
    solver: str = DEFAULT_SOLVER,
    factor: bool = True,
    symmetry: bool = True,
) -> SynthesisResult:
    """Decide realizability of ``formula`` with inputs ``ins`` and outputs ``outs``.

    ``realizable`` is ``True`` (``mealy``: the system's Mealy machine, observations = input
    valuations, actions = output valuations), ``False`` or ``None`` (undecided: a timeout or,
    for ``sat``, ``max_states`` on both sides). ``max_states``, ``solver``, ``factor`` and
    ``symmetry`` are options of the ``sat`` engine (:func:`ltlsynt_bounded`).
    """
    if engine not in LTL_ENGINES:
        raise ValueError(
            f"unknown LTL synthesis engine {engine!r}; known: {', '.join(LTL_ENGINES)}"
        )
    check_partition(formula, ins, outs)
    if engine == "knowledge":
        return ltlsynt_knowledge(formula, list(ins), list(outs), timeout=timeout)
    return ltlsynt_bounded(
        formula,
        ins,
        outs,
        timeout=timeout,
        max_states=max_states,
        solver=solver,
        factor=factor,
        symmetry=symmetry,
    )
