"""LTL formulas: parsing with Spot, proposition checks, and direct evaluation on lasso words.

``evaluate_lasso`` implements the LTL semantics by recursion over the syntax tree (fixpoints over
the finitely many positions of a lasso word); it does not use Spot's translation and serves as
the reference that the automata of :mod:`synthesis.automata` are tested against.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import spot

from synthesis.automata.errors import FormulaError  # re-exported; its home needs no Spot

__all__ = [
    "FormulaError",
    "parse_formula",
    "atomic_propositions",
    "fresh_copy",
    "evaluate_lasso",
    "evaluate_lasso_positions",
]


# Next and strong next (equivalent on infinite words); ``op_strong_X`` is not exported by every
# Spot build, so take its kind from a parsed formula.
_X_KINDS = (spot.op_X, spot.formula("X[!]a").kind())


def parse_formula(
    text: str | spot.formula, propositions: Iterable[str] | None = None
) -> spot.formula:
    """Parse ``text`` in Spot's LTL syntax.

    If ``propositions`` is given, every atomic proposition of the formula must be one of them,
    otherwise ``FormulaError`` names the unknown ones. A ``spot.formula`` is accepted as is (after
    the proposition check). Spot's diagnostics (with the error position) are in the message.
    """
    if isinstance(text, spot.formula):
        f = text
    else:
        if not isinstance(text, str):
            raise FormulaError(f"formula must be a string, got {type(text).__name__}")
        if not text.strip():
            raise FormulaError("empty formula")
        try:
            f = spot.formula(text)
        except SyntaxError as exc:
            diag = str(exc).strip("\n")
            raise FormulaError(f"cannot parse formula {text!r}:\n{diag}") from None
    if not f.is_ltl_formula():
        raise FormulaError(f"{text!s} is not an LTL formula (SERE/PSL operators are unsupported)")
    if propositions is not None:
        if isinstance(propositions, str):
            raise FormulaError(
                f"propositions must be a collection of names, got the string {propositions!r}"
            )
        allowed = set(propositions)
        unknown = [p for p in atomic_propositions(f) if p not in allowed]
        if unknown:
            names = ", ".join(map(repr, unknown))
            raise FormulaError(
                f"formula {str(text)!r} uses unknown proposition(s) {names};"
                f" known: {', '.join(sorted(allowed)) or '(none)'}"
            )
    return f


def atomic_propositions(formula: str | spot.formula) -> tuple[str, ...]:
    """The sorted names of the atomic propositions of ``formula``."""
    f = parse_formula(formula) if isinstance(formula, str) else formula
    names: set[str] = set()

    def visit(g: spot.formula) -> bool:
        if g.kind() == spot.op_ap:
            names.add(g.ap_name())
        return False

    f.traverse(visit)
    return tuple(sorted(names))


def fresh_copy(formula: str | spot.formula) -> spot.formula:
    """A newly parsed copy of ``formula`` (Spot's translator may rewrite its argument)."""
    return parse_formula(str(formula))


# ---------------------------------------------------------------------------------------------
# Direct LTL semantics on lasso words
# ---------------------------------------------------------------------------------------------


def evaluate_lasso_positions(
    formula: str | spot.formula,
    prefix: Sequence[Iterable[str]],
    cycle: Sequence[Iterable[str]],
) -> np.ndarray:
    """Truth value of ``formula`` at every position of the lasso ``prefix . cycle^omega``.

    Position ``i < len(prefix) + len(cycle)``; the successor of the last position is
    ``len(prefix)``. Returns a bool array of length ``len(prefix) + len(cycle)``.
    """
    if len(cycle) == 0:
        raise ValueError("the cycle of a lasso word must not be empty")
    f = parse_formula(formula) if isinstance(formula, str) else formula
    letters = [frozenset(s) for s in prefix] + [frozenset(s) for s in cycle]
    n = len(letters)
    succ = np.arange(1, n + 1)
    succ[-1] = len(prefix)
    memo: dict[str, np.ndarray] = {}

    def fixpoint(step, least: bool) -> np.ndarray:
        # iterate Z = step(Z[succ]) from all-false (least) or all-true (greatest) to a fixpoint
        z = np.full(n, not least, dtype=bool)
        while True:
            nz = step(z[succ])
            if np.array_equal(nz, z):
                return z
            z = nz

    def until_lfp(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return fixpoint(lambda nxt: b | (a & nxt), least=True)  # Z = b | (a & X Z)

    def release_gfp(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return fixpoint(lambda nxt: b & (a | nxt), least=False)  # Z = b & (a | X Z)

    def weak_until_gfp(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return fixpoint(lambda nxt: b | (a & nxt), least=False)  # Z = b | (a & X Z)

    def strong_release_lfp(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return fixpoint(lambda nxt: b & (a | nxt), least=True)  # Z = b & (a | X Z)

    def ev(g: spot.formula) -> np.ndarray:
        key = str(g)
        if key in memo:
            return memo[key]
        k = g.kind()
        if k == spot.op_tt:
            r = np.ones(n, dtype=bool)
        elif k == spot.op_ff:
            r = np.zeros(n, dtype=bool)
        elif k == spot.op_ap:
            name = g.ap_name()
            r = np.array([name in s for s in letters], dtype=bool)
        elif k == spot.op_Not:
            r = ~ev(g[0])
        elif k == spot.op_And:
            r = np.ones(n, dtype=bool)
            for c in g:
                r = r & ev(c)
        elif k == spot.op_Or:
            r = np.zeros(n, dtype=bool)
            for c in g:
                r = r | ev(c)
        elif k == spot.op_Implies:
            r = ~ev(g[0]) | ev(g[1])
        elif k == spot.op_Equiv:
            r = ev(g[0]) == ev(g[1])
        elif k == spot.op_Xor:
            r = ev(g[0]) != ev(g[1])
        elif k in _X_KINDS:
            r = ev(g[0])[succ]
        elif k == spot.op_F:
            r = until_lfp(np.ones(n, dtype=bool), ev(g[0]))
        elif k == spot.op_G:
            r = release_gfp(np.zeros(n, dtype=bool), ev(g[0]))
        elif k == spot.op_U:
            r = until_lfp(ev(g[0]), ev(g[1]))
        elif k == spot.op_R:
            r = release_gfp(ev(g[0]), ev(g[1]))
        elif k == spot.op_W:
            r = weak_until_gfp(ev(g[0]), ev(g[1]))
        elif k == spot.op_M:
            r = strong_release_lfp(ev(g[0]), ev(g[1]))
        else:
            raise FormulaError(f"operator {g.kindstr()} in {g} is not supported by evaluate_lasso")
        memo[key] = r
        return r

    return ev(f).copy()


def evaluate_lasso(
    formula: str | spot.formula,
    prefix: Sequence[Iterable[str]],
    cycle: Sequence[Iterable[str]],
) -> bool:
    """Whether the lasso word ``prefix . cycle^omega`` (letters = sets of true propositions)
    satisfies ``formula``, by direct evaluation of the LTL semantics (no automata)."""
    return bool(evaluate_lasso_positions(formula, prefix, cycle)[0])
