"""What every synthesis engine returns."""

from __future__ import annotations

from dataclasses import dataclass, field

from synthesis.controller.mealy import MealyMachine


@dataclass
class SynthesisResult:
    """The outcome of one synthesis run.

    ``realizable`` is ``True`` (``mealy`` is a controller), ``False`` (proved unrealizable) or
    ``None`` (a bound or the timeout was reached first). ``report`` holds the engine's figures
    (``engine``, ``automaton_states``, ``product_states``, ``controller_states``, ``seconds``,
    encoding sizes, ...), JSON-serialisable.
    """

    realizable: bool | None
    mealy: MealyMachine | None
    report: dict[str, object] = field(default_factory=dict)
