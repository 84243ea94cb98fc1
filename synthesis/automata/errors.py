"""The automata package's error for formulas, importable without Spot."""

from __future__ import annotations


class FormulaError(ValueError):
    """A formula that does not parse, uses an unknown proposition, or is unsupported."""
