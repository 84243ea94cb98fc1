"""The errors of the abstraction stage."""

from __future__ import annotations


class AbstractionError(ValueError):
    """Bad arguments to :func:`abstract` or to an :class:`Abstraction` query."""


class ProblemAbstractionError(ValueError):
    """A control problem that cannot be abstracted as given."""
