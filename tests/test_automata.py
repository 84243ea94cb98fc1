"""Tests of ``synthesis.automata`` against the direct LTL semantics (``synthesis.automata.ltl``)."""

from __future__ import annotations

import random
import time

import numpy as np
import pytest
import spot

from synthesis.automata.explicit import AutomatonError, ExplicitAutomaton, accepts_lasso
from synthesis.automata.hoa import from_hoa, to_hoa
from synthesis.automata.ltl import FormulaError, evaluate_lasso
from synthesis.automata.monitor import Monitor, monitor
from synthesis.automata.scc import scc_csr, strongly_connected_components
from synthesis.automata.translate import (
    buchi,
    deterministic_buchi,
    spot_translate,
    universal_cobuchi,
)

TASK = "G !obstacle & G F pickup & G F dropoff"
TASK_PROPS = ("dropoff", "obstacle", "pickup")


def props_of(letter: int, props: tuple[str, ...]) -> frozenset[str]:
    return frozenset(p for i, p in enumerate(props) if letter >> i & 1)


def check_word(formula: str, props: tuple[str, ...], prefix: list[int], cycle: list[int]) -> None:
    """All constructions agree with the direct semantics on ``prefix . cycle^omega``."""
    truth = evaluate_lasso(
        formula, [props_of(x, props) for x in prefix], [props_of(x, props) for x in cycle]
    )
    b = buchi(formula, props)
    u = universal_cobuchi(formula, props)
    d = deterministic_buchi(formula, props)
    assert accepts_lasso(b, prefix, cycle) is truth, (formula, prefix, cycle)
    assert accepts_lasso(u, prefix, cycle, universal=True) is truth, (formula, prefix, cycle)
    if d is not None:
        assert accepts_lasso(d, prefix, cycle) is truth, (formula, prefix, cycle)


# --- the Spot 2.13 soundness bug -------------------------------------------------------------


def test_regression_spot_sbacc_bug_buchi_accepts() -> None:
    # Spot 2.13's state-based Buchi output with simulation reductions rejects cycle{!a & d}.
    f = "Fa R XXd"
    b = buchi(f)
    assert b.propositions == ("a", "d")
    w = b.letter({"d"})
    assert evaluate_lasso(f, [], [frozenset({"d"})])
    assert accepts_lasso(b, [], [w])


def test_regression_spot_sbacc_bug_uca() -> None:
    f = "Fa R XXd"
    u = universal_cobuchi(f)
    w = u.letter({"d"})
    # The negation's Buchi automaton must reject the word ...
    assert not accepts_lasso(u, [], [w], universal=False)
    # ... so the universal reading accepts it.
    assert accepts_lasso(u, [], [w], universal=True)
    d = deterministic_buchi(f)
    assert d is not None and accepts_lasso(d, [], [w])


def test_spot_translate_refuses_state_based_acceptance() -> None:
    with pytest.raises(ValueError, match="state-based"):
        spot_translate("Fa R XXd", "sbacc")


def test_translation_does_not_rewrite_the_argument() -> None:
    f = spot.formula("Fa R XXd")
    before = str(f)
    universal_cobuchi(f)
    deterministic_buchi(f)
    assert str(f) == before


# --- randomized agreement with the direct semantics -----------------------------------------


@pytest.mark.parametrize(("n_props", "seed"), [(2, 3), (3, 5)])
def test_random_formulas_agree_with_semantics(n_props: int, seed: int) -> None:
    props = ("a", "b", "c")[:n_props]
    rng = random.Random(seed)
    gen = spot.randltl(list(props), seed=seed, tree_size=(5, 20), output="ltl")
    n_letters = 1 << n_props
    n_dba = 0
    for _ in range(60):
        f = str(next(gen))
        b = buchi(f, props)
        u = universal_cobuchi(f, props)
        d = deterministic_buchi(f, props)
        assert b.complete and u.complete
        rec = spot.mp_class(spot.formula(f)) in ("B", "G", "S", "O", "R")
        assert (d is not None) == rec, f
        if d is not None:
            n_dba += 1
            assert d.deterministic and d.complete and d.kind == "dba"
        for _ in range(6):
            prefix = [rng.randrange(n_letters) for _ in range(rng.randrange(4))]
            cycle = [rng.randrange(n_letters) for _ in range(1 + rng.randrange(4))]
            truth = evaluate_lasso(
                f, [props_of(x, props) for x in prefix], [props_of(x, props) for x in cycle]
            )
            assert accepts_lasso(b, prefix, cycle) is truth, (f, prefix, cycle)
            assert accepts_lasso(u, prefix, cycle, universal=True) is truth, (f, prefix, cycle)
            if d is not None:
                assert accepts_lasso(d, prefix, cycle) is truth, (f, prefix, cycle)
    assert n_dba > 10


@pytest.mark.parametrize(
    "formula",
    [
        # Spot's 'deterministic' output is not deterministic for these recurrence formulas.
        "G(XXb M Fb)",  # parity determinization + post-processing gives a DBA
        "!(Gb <-> (Fc W Xb))",
        "F(!c M (Gb R Fc)) | (b U a)",  # it does not: the dual of to_dca(!f) does
        "(Fa -> b) R Fc",
        "G(Fb -> Fc) & ((c | Xa) R X!a)",
    ],
)
def test_dba_fallback_formulas(formula: str) -> None:
    props = ("a", "b", "c")
    assert not spot.is_deterministic(spot_translate(formula, "deterministic", "complete"))
    d = deterministic_buchi(formula, props)
    assert d is not None and d.deterministic
    rng = random.Random(1)
    for _ in range(30):
        prefix = [rng.randrange(8) for _ in range(rng.randrange(3))]
        cycle = [rng.randrange(8) for _ in range(1 + rng.randrange(3))]
        check_word(formula, props, prefix, cycle)


# --- structure -------------------------------------------------------------------------------


def test_extra_propositions_are_dont_cares() -> None:
    props = ("x", "a", "y")
    u = universal_cobuchi("G a", props)
    assert u.propositions == props and u.n_letters == 8
    for q in range(u.n_states):
        for letter in range(8):
            # Flipping x or y (bits 0 and 2) does not change the transitions.
            assert u.successors(q, letter) == u.successors(q, letter & 0b010)
    a = u.letter({"a"})
    assert accepts_lasso(u, [a | 1], [a | 4], universal=True)
    assert not accepts_lasso(u, [a, 0], [a], universal=True)


def test_propositions_must_cover_formula() -> None:
    with pytest.raises(FormulaError, match="'b'"):
        universal_cobuchi("G (a -> F b)", ("a",))
    with pytest.raises(FormulaError, match="'b'"):
        deterministic_buchi("G (a -> F b)", ("a",))
    with pytest.raises(FormulaError):
        universal_cobuchi("G (a & ")


def test_trivial_formulas() -> None:
    for f, truth in [("true", True), ("false", False)]:
        u = universal_cobuchi(f, ("a",))
        d = deterministic_buchi(f, ("a",))
        b = buchi(f, ("a",))
        assert u.complete and d is not None and d.complete
        for cycle in ([0], [1], [0, 1]):
            assert accepts_lasso(u, [], cycle, universal=True) is truth
            assert accepts_lasso(b, [], cycle) is truth
            assert accepts_lasso(d, [], cycle) is truth


def test_completion_keeps_universal_meaning() -> None:
    # Spot's automaton of !(G a) = F !a is incomplete (after !a it is fine, before, the a-letter
    # loops). The completed UCA must still accept exactly the words satisfying G a.
    u = universal_cobuchi("G a", ("a",))
    assert u.complete
    aut = spot_translate("!(a U b)")
    assert not spot.is_complete(aut)  # the completion code path is exercised below
    u2 = universal_cobuchi("a U b", ("a", "b"))
    assert u2.complete and u2.n_states == aut.num_states() + 1
    sink = u2.n_states - 1
    assert all(u2.successors(sink, x) == ((sink, False),) for x in range(4))
    for prefix, cycle in [([1, 1], [2]), ([1, 0], [2]), ([], [1]), ([3], [0]), ([0], [2])]:
        check_word("a U b", ("a", "b"), prefix, cycle)


def test_dba_absent_for_persistence() -> None:
    assert deterministic_buchi("F G a") is None
    with pytest.raises(FormulaError, match="no deterministic Buchi"):
        monitor("F G a")


def test_explicit_automaton_validation() -> None:
    with pytest.raises(AutomatonError):
        ExplicitAutomaton(("a",), 1, (0,), [[((0, False),)]], "buchi", True, True)
    with pytest.raises(AutomatonError):
        ExplicitAutomaton(("a",), 1, (1,), [[((0, False),)] * 2], "buchi", True, True)
    with pytest.raises(AutomatonError):
        ExplicitAutomaton(("a",), 1, (0,), [[((0, False),)] * 2], "parity", True, True)


def test_accepts_lasso_hand_made() -> None:
    # Two states; letter 1 (a) goes to state 1 marked, letter 0 stays in 0.
    aut = ExplicitAutomaton(
        ("a",),
        2,
        (0,),
        [[((0, False),), ((1, True),)], [((0, False),), ((1, True),)]],
        "dba",
        True,
        True,
    )
    assert accepts_lasso(aut, [], [0, 1])
    assert not accepts_lasso(aut, [1, 1], [0])
    assert accepts_lasso(aut, [1, 1], [0], universal=True)
    with pytest.raises(ValueError, match="cycle"):
        accepts_lasso(aut, [1], [])
    with pytest.raises(ValueError, match="letter"):
        accepts_lasso(aut, [], [2])


def _reach(adj: list[list[int]]) -> list[set[int]]:
    out = []
    for v in range(len(adj)):
        seen, stack = {v}, [v]
        while stack:
            for w in adj[stack.pop()]:
                if w not in seen:
                    seen.add(w)
                    stack.append(w)
        out.append(seen)
    return out


def test_scc() -> None:
    comp = strongly_connected_components(5, [[1], [2], [0, 3], [4], [3]])
    assert comp[0] == comp[1] == comp[2]
    assert comp[3] == comp[4] != comp[0]


def test_scc_random_graphs_against_reachability() -> None:
    rng = random.Random(4)
    for _ in range(150):
        n = rng.randrange(1, 10)
        adj = [[rng.randrange(n) for _ in range(rng.randrange(3))] for _ in range(n)]
        reach = _reach(adj)
        comp = strongly_connected_components(n, adj)
        ptr = np.cumsum([0] + [len(a) for a in adj])
        idx = np.array([w for a in adj for w in a], dtype=np.int64)
        assert np.array_equal(scc_csr(ptr, idx), comp)
        for u in range(n):
            for v in range(n):
                assert (comp[u] == comp[v]) == (v in reach[u] and u in reach[v])


def test_scc_large_graph() -> None:
    n = 20005
    adj = [[i + 1] for i in range(n - 1)] + [[0]]  # one long cycle: deep, no recursion limit
    comp = strongly_connected_components(n, adj)
    assert (comp == comp[0]).all()
    adj[-1] = []
    comp = strongly_connected_components(n, adj)
    assert len(set(comp.tolist())) == n
    with pytest.raises(ValueError, match="out of range"):
        scc_csr(np.array([0, 1]), np.array([3]))


def test_letter_enumeration_is_fast() -> None:
    props = tuple(f"p{i}" for i in range(10))
    f = "G(p0 -> F p1) & G(p2 -> F (p3 & X p4)) & G !p5 & (p6 U p7) & G F (p8 | p9)"
    t = time.perf_counter()
    u = universal_cobuchi(f, props)
    assert time.perf_counter() - t < 1.0
    assert u.n_letters == 1024
    # Spot-free spot check of some edges: G !p5 is violated by any letter with p5.
    p5 = u.letter({"p5", "p6"})
    assert not accepts_lasso(u, [p5], [u.letter({"p7", "p8"})], universal=True)
    good = u.letter({"p7", "p8"})
    assert accepts_lasso(u, [], [good], universal=True)


# --- monitor ---------------------------------------------------------------------------------


def test_monitor_default_task() -> None:
    m = monitor(TASK, TASK_PROPS)
    assert isinstance(m, Monitor)
    assert m.automaton.kind == "dba"
    assert m.next_state.shape == (m.n_states, 8) and m.accepting.shape == (m.n_states, 8)
    assert m.next_state.dtype.kind == "i" and m.accepting.dtype == bool
    assert np.isfinite(m.distance[m.initial]) and not m.violating[m.initial]
    obstacle = m.letter({"obstacle"})
    # Any letter with obstacle leads to a violating state, which is absorbing.
    for q in np.flatnonzero(~m.violating):
        for extra in ([], ["pickup"], ["dropoff", "pickup"]):
            q2, acc = m.step(int(q), m.letter({"obstacle", *extra}))
            assert m.violating[q2] and not acc
    bad, _ = m.step(m.initial, obstacle)
    assert np.isinf(m.distance[bad])
    assert all(m.violating[m.step(bad, x)[0]] for x in range(8))
    # pickup then dropoff, repeated: an accepting transition is taken eventually.
    q, seen = m.initial, False
    for _ in range(4):
        for props in (["pickup"], ["dropoff"]):
            q, acc = m.step(q, m.letter(props))
            seen |= acc
            assert not m.violating[q]
    assert seen
    # Only pickups never give an accepting transition after the first one.
    q = m.initial
    for _ in range(3):
        q, _ = m.step(q, m.letter({"pickup"}))
    q, acc = m.step(q, m.letter({"pickup"}))
    assert not acc
    with pytest.raises(FormulaError, match="'teleport'"):
        m.letter({"teleport"})


def test_monitor_distance_is_shortest_path() -> None:
    m = monitor("G F (a & X X b)", ("a", "b"))
    assert not m.violating.any()
    # Distance by brute-force BFS over letters.
    for q0 in range(m.n_states):
        frontier, depth, found = {q0}, 0, None
        while found is None and depth <= m.n_states + 1:
            depth += 1
            nxt = set()
            for q in frontier:
                for x in range(m.n_letters):
                    q2, acc = m.step(q, x)
                    if acc and not m.violating[q2]:
                        found = depth
                    nxt.add(q2)
            frontier = nxt
        assert m.distance[q0] == found


def test_monitor_with_extra_propositions() -> None:
    m = monitor("G F a", ("b", "a"))
    assert m.n_letters == 4
    assert np.array_equal(m.next_state[:, 0], m.next_state[:, 1])  # b is a don't-care
    q, acc = m.step(m.initial, m.letter({"a", "b"}))
    assert acc and m.distance[m.initial] == 1


def test_monitor_safety_violation() -> None:
    m = monitor("G (a -> X !a)", ("a",))
    q, _ = m.step(m.initial, 1)
    q, _ = m.step(q, 1)
    assert m.violating[q] and np.isinf(m.distance[q])
    assert not m.violating[m.initial]


# --- HOA -------------------------------------------------------------------------------------


@pytest.mark.parametrize("formula", [TASK, "Fa R XXd", "G(a -> F b) U c", "false"])
def test_hoa_round_trip(formula: str) -> None:
    for aut in (universal_cobuchi(formula), deterministic_buchi(formula)):
        assert aut is not None
        text = to_hoa(aut)
        assert text.startswith("HOA: v1")
        back = from_hoa(text, aut.propositions)
        assert back.propositions == aut.propositions
        assert back.n_states == aut.n_states and back.initial == aut.initial
        assert back.edges == aut.edges
        assert back.kind == aut.kind
        assert from_hoa(text).propositions == aut.propositions
        # Spot reads it back with the same language.
        spot_aut = spot.automaton(text)
        assert spot_aut.num_states() == aut.n_states


def test_hoa_multiple_initial_states() -> None:
    aut = ExplicitAutomaton(
        ("a",),
        2,
        (0, 1),
        [[(), ((0, True),)], [((1, True),), ()]],
        "buchi",
        False,
        False,
    )
    back = from_hoa(to_hoa(aut))
    assert back.complete
    for prefix, cycle in [([], [1]), ([], [0]), ([0], [1]), ([1], [0, 1])]:
        for universal in (False, True):
            assert accepts_lasso(back, prefix, cycle, universal) == accepts_lasso(
                aut, prefix, cycle, universal
            )


@pytest.mark.parametrize(
    "text",
    [
        "",
        "not an automaton",
        "HOA: v1\nfoo",
        'HOA: v1\nStates: 2\nStart: 0\nAP: 1 "a"\nAcceptance: 1 Inf(0)\n--BODY--\n'
        "State: 0\n[0] 5\n--END--\n",
        'HOA: v1\nStates: 1\nStart: 0\nAP: 1 "a"\nAcceptance: 2 Fin(0)&Inf(1)\n--BODY--\n'
        "State: 0\n[0] 0 {0 1}\n--END--\n",
        'HOA: v1\nStates: 2\nStart: 0&1\nAP: 1 "a"\nAcceptance: 1 Inf(0)\n--BODY--\n'
        "State: 0\n[0] 0 {0}\nState: 1\n[!0] 1 {0}\n--END--\n",
        "echo hello |",
    ],
)
def test_from_hoa_rejects_malformed(text: str) -> None:
    with pytest.raises(AutomatonError):
        from_hoa(text)


def test_from_hoa_propositions() -> None:
    text = to_hoa(universal_cobuchi("G a"))
    with pytest.raises(AutomatonError, match="'a'"):
        from_hoa(text, ("b",))
    wide = from_hoa(text, ("b", "a"))
    assert wide.n_letters == 4


def test_from_hoa_generalized_buchi() -> None:
    text = (
        'HOA: v1\nStates: 1\nStart: 0\nAP: 2 "a" "b"\nAcceptance: 2 Inf(0)&Inf(1)\n'
        "--BODY--\nState: 0\n[0] 0 {0}\n[1] 0 {1}\n--END--\n"
    )
    aut = from_hoa(text)
    # Accepts the words with infinitely many a and infinitely many b and no letter with
    # neither (such a letter has no transition, so the completed automaton goes to its sink).
    assert accepts_lasso(aut, [], [1, 2])
    assert not accepts_lasso(aut, [], [1])
    assert not accepts_lasso(aut, [], [3, 0])
