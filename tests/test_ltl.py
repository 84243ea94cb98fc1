"""Tests of ``synthesis.automata.ltl``: parsing, propositions, direct lasso evaluation."""

from __future__ import annotations

import pytest
import spot

from synthesis.automata.ltl import (
    FormulaError,
    atomic_propositions,
    evaluate_lasso,
    evaluate_lasso_positions,
    parse_formula,
)


def W(*letters: str) -> list[frozenset[str]]:
    """Letters written as strings of one-character propositions ('' = empty set)."""
    return [frozenset(s) for s in letters]


def test_parse_formula_returns_spot_formula() -> None:
    f = parse_formula("G (a -> F b)")
    assert isinstance(f, spot.formula)
    assert f == spot.formula("G(a -> Fb)")
    assert parse_formula(f) is f


def test_parse_error_names_formula_and_diagnostic() -> None:
    with pytest.raises(FormulaError) as exc:
        parse_formula("G (a & ")
    msg = str(exc.value)
    assert "G (a & " in msg
    assert "missing closing parenthesis" in msg
    assert "^" in msg  # Spot's position marker
    assert isinstance(exc.value, ValueError)


@pytest.mark.parametrize("text", ["", "   ", "a U", "(a", "G )"])
def test_parse_errors(text: str) -> None:
    with pytest.raises(FormulaError):
        parse_formula(text)


def test_unknown_proposition_is_named() -> None:
    with pytest.raises(FormulaError, match="'obstacel'"):
        parse_formula("G !obstacel & F pickup", ["obstacle", "pickup"])
    assert parse_formula("G !obstacle", ["obstacle", "pickup"]) == spot.formula("G!obstacle")
    with pytest.raises(FormulaError, match="string"):
        parse_formula("G a", "abc")


def test_non_ltl_is_rejected() -> None:
    with pytest.raises(FormulaError, match="not an LTL formula"):
        parse_formula("{a;b}[]-> c")


def test_atomic_propositions_sorted() -> None:
    assert atomic_propositions("G(pickup -> F dropoff) & G !obstacle") == (
        "dropoff",
        "obstacle",
        "pickup",
    )
    assert atomic_propositions(spot.formula("true")) == ()
    assert atomic_propositions("b U (a & X b)") == ("a", "b")


@pytest.mark.parametrize(
    ("formula", "prefix", "cycle", "expected"),
    [
        ("true", [], [""], True),
        ("false", [], [""], False),
        ("a", ["a"], [""], True),
        ("a", [""], ["a"], False),
        ("!a", [""], ["a"], True),
        ("X a", [""], ["a"], True),
        ("X X a", ["", ""], ["a", ""], True),
        ("X[!] a", [""], ["a"], True),
        ("F a", ["", ""], ["", "a"], True),
        ("F a", [], [""], False),
        ("G a", ["a"], ["a"], True),
        ("G a", ["a"], ["a", ""], False),
        ("G F a", [], ["", "", "a"], True),
        ("F G a", ["", ""], ["a", ""], False),
        ("F G a", ["", ""], ["a"], True),
        ("a U b", ["a", "a"], ["b"], True),
        ("a U b", ["a", ""], ["b"], False),
        ("a U b", [], ["a"], False),
        ("a W b", [], ["a"], True),
        ("a W b", ["a", ""], ["b"], False),
        ("a R b", [], ["b"], True),
        ("a R b", ["b"], ["ab", ""], True),
        ("a R b", ["b"], [""], False),
        ("a M b", [], ["b"], False),
        ("a M b", ["b"], ["ab", ""], True),
        ("a -> X b", [""], [""], True),
        ("a -> X b", ["a"], [""], False),
        ("a <-> b", ["ab"], [""], True),
        ("a <-> b", ["a"], [""], False),
        ("a xor b", ["a"], [""], True),
        ("a xor b", ["ab"], [""], False),
        ("(a | b) & !c", ["b"], [""], True),
        ("G (a -> F b)", ["a"], ["", "b"], True),
        ("G (a -> F b)", ["b"], ["a", ""], False),
        ("Fa R XXd", [], ["d"], True),
        ("Fa R XXd", [""], ["d"], True),
        ("Fa R XXd", [], ["d", ""], False),
        ("Fa R XXd", [], ["d", "a"], True),
    ],
)
def test_evaluate_lasso_cases(
    formula: str, prefix: list[str], cycle: list[str], expected: bool
) -> None:
    assert evaluate_lasso(formula, W(*prefix), W(*cycle)) is expected


def test_evaluate_lasso_positions_follow_the_loop() -> None:
    # word: (a) (b) ((c) (a))^omega; positions 0..3, successor of 3 is 2.
    vals = evaluate_lasso_positions("X a", W("a", "b"), W("c", "a"))
    assert vals.tolist() == [False, False, True, False]
    vals = evaluate_lasso_positions("G F c", W("a", "b"), W("c", "a"))
    assert vals.all()


def test_evaluate_lasso_equals_unrolled_word() -> None:
    # A lasso and its unrolling denote the same word.
    rng_words = [
        (W("a", ""), W("b", "ab")),
        (W(), W("a", "", "b")),
        (W("ab"), W("", "a")),
    ]
    formulas = ["G F (a & X b)", "a U (b R X a)", "F G !b | X X a", "(a W b) M X !a"]
    for prefix, cycle in rng_words:
        unrolled_prefix = prefix + cycle + cycle[:1]
        unrolled_cycle = cycle[1:] + cycle[:1]
        for f in formulas:
            assert evaluate_lasso(f, prefix, cycle) == evaluate_lasso(
                f, unrolled_prefix, unrolled_cycle
            ), f


def test_evaluate_lasso_duality() -> None:
    words = [(W("a"), W("b", "")), (W(), W("ab")), (W("", "b"), W("a"))]
    pairs = [
        ("a U b", "!(!a R !b)"),
        ("a W b", "(a U b) | G a"),
        ("a M b", "b U (a & b)"),
        ("F a", "!G !a"),
    ]
    for prefix, cycle in words:
        for f, g in pairs:
            assert evaluate_lasso(f, prefix, cycle) == evaluate_lasso(g, prefix, cycle)


def test_evaluate_lasso_rejects_empty_cycle() -> None:
    with pytest.raises(ValueError, match="cycle"):
        evaluate_lasso("a", W("a"), [])
