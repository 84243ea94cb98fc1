"""The errors of the abstraction stage."""

from __future__ import annotations


class AbstractionError(ValueError):
    """Bad arguments to :func:`abstract` or to an :class:`Abstraction` query."""


class ProblemAbstractionError(ValueError):
    """A control problem that cannot be abstracted as given."""


class AbstractionTooLarge(ProblemAbstractionError):
    """The abstraction would need more memory than allowed (refused before building it)."""

    def __init__(self, message: str, needed_bytes: int, limit_bytes: int) -> None:
        super().__init__(message)
        self.needed_bytes = needed_bytes
        self.limit_bytes = limit_bytes

    def __reduce__(self) -> tuple:
        return (type(self), (str(self), self.needed_bytes, self.limit_bytes))
