"""What a run of the certified pipeline is asked to do: its options and the problem's origin."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from synthesis.engines.registry import DEFAULT_ENGINE, ENGINES

ENCODINGS = ("sparse", "tree", "dense")
KNOWLEDGE_MODES = ("auto", "exact", "hull")
OBSERVATION_BOUNDARIES = ("closed", "interior")


class PipelineError(ValueError):
    """A bad option or target of the pipeline, found before any work; ``option`` names the
    field of :class:`SynthesisOptions` (or ``controller_path`` / ``report_path``)."""

    def __init__(self, option: str, message: str) -> None:
        super().__init__(message)
        self.option = option


@dataclass(frozen=True)
class SynthesisOptions:
    """How to run the pipeline (:func:`synthesis.pipeline.run_pipeline`).

    ``engine``: a name of :data:`synthesis.engines.registry.ENGINES`. ``knowledge``: the
    knowledge engine's mode (``auto``, ``exact``, ``hull``; ``None``: the engine's default).
    ``observation_boundary``: ``closed`` or ``interior`` tile observations (``None``: the
    problem's ``extra["observation_boundary"]``, else the abstraction's default). ``encoding``:
    how the controller is stored and certified (``sparse``, ``tree``, ``dense``).
    ``timeout_s``: seconds for the whole run, from its start; ``deadline``: an absolute
    ``time.monotonic()`` (the same clock in a child process); the earlier one holds, and the
    engine stops early enough for the report to be written. ``max_memory``: bytes; the
    abstraction is refused up front when it would need more (a background job also caps the
    child's resident set at it). ``show_progress``: the stages' own progress displays (bars,
    the engine's rounds) on stderr; the pipeline's messages go to the progress callback.
    """

    engine: str = DEFAULT_ENGINE
    knowledge: str | None = None
    observation_boundary: str | None = None
    encoding: str = "sparse"
    timeout_s: float | None = None
    deadline: float | None = None
    max_memory: int | None = None
    show_progress: bool = False

    def validate(self) -> None:
        """Raise :class:`PipelineError` naming the first bad option."""
        if self.engine not in ENGINES:
            known = ", ".join(sorted(ENGINES))
            raise PipelineError("engine", f"unknown engine {self.engine!r}; known: {known}")
        if self.knowledge is not None:
            if self.engine != "knowledge":
                raise PipelineError(
                    "knowledge",
                    f"knowledge mode {self.knowledge!r} applies to the knowledge engine, "
                    f"not to {self.engine!r}",
                )
            _one_of("knowledge", self.knowledge, KNOWLEDGE_MODES)
        if self.observation_boundary is not None:
            _one_of("observation_boundary", self.observation_boundary, OBSERVATION_BOUNDARIES)
        _one_of("encoding", self.encoding, ENCODINGS)
        for name in ("timeout_s", "deadline", "max_memory"):
            value = getattr(self, name)
            if value is not None and not (
                isinstance(value, int | float) and math.isfinite(value) and value > 0
            ):
                raise PipelineError(name, f"{name} must be a finite positive number, got {value}")

    def end(self, start: float | None = None) -> float | None:
        """The absolute deadline (``time.monotonic()``) of a run starting at ``start`` (now)."""
        ends = [] if self.deadline is None else [self.deadline]
        if self.timeout_s is not None:
            ends.append((time.monotonic() if start is None else start) + self.timeout_s)
        return min(ends) if ends else None

    def engine_options(self) -> dict[str, Any]:
        """The engine's keyword arguments beyond the system, formula, timeout and progress."""
        return {} if self.knowledge is None else {"knowledge": self.knowledge}


def _one_of(option: str, value: object, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise PipelineError(option, f"{option} {value!r}: one of {', '.join(allowed)}")


@dataclass(frozen=True)
class ProblemOrigin:
    """Where the problem came from: recorded in the report and the controller file, so that
    ``abocd verify`` and :func:`synthesis.controller.load.load_refined_controller` can rebuild
    the abstraction. Plain metadata; the pipeline does not read it otherwise."""

    env_id: str | None = None
    layout: str | None = None
    layout_sha256: str | None = None
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)

    @classmethod
    def of_environment(
        cls,
        env_id: str,
        env_kwargs: Mapping[str, Any] | None = None,
        layout: str | None = None,
        hash_layout: Callable[[str | None], str | None] | None = None,
    ) -> ProblemOrigin:
        """The origin of ``gymnasium.make(env_id, layout=layout, **env_kwargs)``: the layout
        (``layout``, else ``env_kwargs["layout"]``) apart from the other keyword arguments, a
        layout file's path made absolute (the file is found from anywhere), its digest from
        ``hash_layout`` (e.g. :func:`abocd_gym.fingerprint.layout_sha256`)."""
        kwargs = dict(env_kwargs or {})
        if layout is None and "layout" in kwargs:
            layout = str(kwargs.pop("layout"))
        if layout is not None and Path(layout).is_file():
            layout = str(Path(layout).resolve())
        digest = None if hash_layout is None else hash_layout(layout)
        return cls(env_id, layout, digest, kwargs)

    def make_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of ``gymnasium.make`` for this origin (layout included)."""
        kwargs = dict(self.env_kwargs)
        if self.layout is not None:
            kwargs["layout"] = self.layout
        return kwargs
