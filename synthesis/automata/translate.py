"""Task automata with explicitly enumerated letters, built with Spot.

A letter is an int bitmask over a tuple of propositions (bit ``i`` = ``propositions[i]`` is
true). Two constructions are offered:

- ``universal_cobuchi(f)``: the universal co-Buchi automaton (UCA) of ``f``, i.e. a complete
  transition-based Buchi automaton of ``!f`` read universally: its marked transitions are
  rejecting, and a word satisfies ``f`` iff every run visits marked transitions finitely often.
- ``deterministic_buchi(f)``: a deterministic complete transition-based Buchi automaton of ``f``
  when one exists (``f`` is a recurrence property), else ``None``; ``Monitor`` wraps it as a
  reward machine.

Soundness notes: Spot 2.13 loses words with state-based Buchi output and simulation reductions
(``translate(f, 'Buchi', 'sbacc')``; e.g. ``Fa R XXd`` rejects ``cycle{!a & d}``), so we only
build transition-based automata and also pass ``ba-simul=0``. Every translation works on a fresh
copy of the formula, parsed again from its string.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import spot
from spot import buddy

from synthesis.automata.explicit import MAX_PROPOSITIONS, AutomatonError, ExplicitAutomaton
from synthesis.automata.ltl import FormulaError, atomic_propositions, parse_formula

#: Extra translation options: no simulation-based reductions that must preserve state-based
#: acceptance (the source of Spot 2.13's unsound 'sbacc' output).
_XARGS = "ba-simul=0"


def spot_translate(formula: str | spot.formula, *args: str, xargs: str | None = _XARGS):
    """``spot.translate`` on a fresh copy of ``formula`` with transition-based Buchi acceptance.

    ``args`` are extra Spot preferences (e.g. ``"deterministic"``, ``"complete"``); requests for
    state-based acceptance (``"sbacc"``) are refused because Spot 2.13 is unsound with them.
    """
    for a in args:
        if a.lower().replace("-", "").replace("_", "") in ("sbacc", "statebasedacceptance"):
            raise ValueError("state-based acceptance is refused (unsound in Spot 2.13)")
    f = parse_formula(str(formula))  # fresh copy: Spot may rewrite its argument
    return spot.translate(f, "Buchi", *args, xargs=xargs)


def check_propositions(
    needed: Iterable[str], propositions: Sequence[str] | None, what: str
) -> tuple[str, ...]:
    needed = tuple(sorted(set(needed)))
    if propositions is None:
        props = needed
    else:
        if isinstance(propositions, str):
            raise FormulaError(
                f"propositions must be a sequence of names, got the string {propositions!r}"
            )
        props = tuple(propositions)
        if len(set(props)) != len(props):
            raise FormulaError(f"duplicate propositions in {props}")
        missing = [p for p in needed if p not in props]
        if missing:
            raise FormulaError(
                f"{what} uses proposition(s) {', '.join(map(repr, missing))} not among the "
                f"given propositions {props}"
            )
    if len(props) > MAX_PROPOSITIONS:
        raise FormulaError(
            f"{len(props)} propositions: at most {MAX_PROPOSITIONS} are supported (letters are "
            "enumerated explicitly)"
        )
    return props


def _marking(aut) -> tuple[str, object]:
    """How to read the acceptance of a Spot automaton as a single Buchi mark."""
    acc = aut.acc()
    if acc.is_t():
        return "all", None
    if acc.is_f():
        return "none", None
    if acc.is_buchi():
        return "set", 0
    raise AutomatonError(f"unsupported acceptance condition {aut.get_acceptance()} (need Buchi)")


def explicit_from_spot(
    aut, propositions: Sequence[str] | None = None, kind: str = "buchi"
) -> ExplicitAutomaton:
    """Enumerate the letters of a Spot ``twa_graph`` with Buchi (or trivial) acceptance.

    Missing transitions are completed with a non-marked sink state (non-accepting for the
    Buchi reading, non-rejecting for the universal co-Buchi reading, so both languages are kept).
    """
    if not aut.is_existential():
        raise AutomatonError("automata with universal branching are not supported")
    acc = aut.acc()
    if not (acc.is_t() or acc.is_f() or acc.is_buchi()) and acc.is_generalized_buchi():
        aut = spot.degeneralize_tba(aut)
    mode, _ = _marking(aut)
    bdict = aut.get_dict()
    aps = [ap.ap_name() for ap in aut.ap()]
    props = check_propositions(aps, propositions, "the automaton")
    n = len(props)
    n_letters = 1 << n
    letters = np.arange(n_letters, dtype=np.int64)
    bitcol = {
        bdict.varnum(ap): ((letters >> props.index(ap.ap_name())) & 1).astype(bool)
        for ap in aut.ap()
    }
    ones = np.ones(n_letters, dtype=bool)
    zeros = np.zeros(n_letters, dtype=bool)
    memo: dict[int, np.ndarray] = {buddy.bddtrue.id(): ones, buddy.bddfalse.id(): zeros}

    def mask(b) -> np.ndarray:
        key = b.id()
        r = memo.get(key)
        if r is None:
            var = buddy.bdd_var(b)
            if var not in bitcol:
                raise AutomatonError(f"edge guard uses BDD variable {var} that is not an AP")
            r = np.where(bitcol[var], mask(buddy.bdd_high(b)), mask(buddy.bdd_low(b)))
            memo[key] = r
        return r

    n_states = aut.num_states()
    rows: list[list[set[tuple[int, bool]]]] = [
        [set() for _ in range(n_letters)] for _ in range(n_states)
    ]
    for e in aut.edges():
        m = mask(e.cond)
        if mode == "all":
            marked = True
        elif mode == "none":
            marked = False
        else:
            marked = bool(e.acc.has(0))
        t = (int(e.dst), marked)
        row = rows[e.src]
        for letter in np.flatnonzero(m).tolist():
            row[letter].add(t)
    edges: list[list[tuple[tuple[int, bool], ...]]] = [
        [tuple(sorted(s)) for s in row] for row in rows
    ]
    init = aut.get_init_state_number()
    if aut.is_univ_dest(init):
        raise AutomatonError("universal initial states are not supported")
    incomplete = any(len(t) == 0 for row in edges for t in row)
    if incomplete:
        sink = n_states
        for row in edges:
            for letter in range(n_letters):
                if not row[letter]:
                    row[letter] = ((sink, False),)
        edges.append([((sink, False),)] * n_letters)
        n_states += 1
    deterministic = all(len(t) == 1 for row in edges for t in row)
    if kind == "dba" and not deterministic:
        raise AutomatonError("kind 'dba' requested for a non-deterministic automaton")
    return ExplicitAutomaton(
        propositions=props,
        n_states=n_states,
        initial=(int(init),),
        edges=edges,
        kind=kind,
        deterministic=deterministic,
        complete=True,
    )


def universal_cobuchi(
    formula: str | spot.formula, propositions: Sequence[str] | None = None
) -> ExplicitAutomaton:
    """The universal co-Buchi automaton of ``formula``.

    It is a complete transition-based Buchi automaton of ``!formula``; read universally, its
    marked transitions are rejecting and a word satisfies ``formula`` iff every run visits
    marked transitions only finitely often. Default propositions: those of the formula.
    """
    f = parse_formula(str(formula), propositions)
    props = check_propositions(atomic_propositions(f), propositions, f"formula {str(f)!r}")
    neg = spot.formula.Not(parse_formula(str(f)))
    aut = spot_translate(neg)
    return explicit_from_spot(aut, props, kind="buchi")


def buchi(
    formula: str | spot.formula, propositions: Sequence[str] | None = None
) -> ExplicitAutomaton:
    """A complete (nondeterministic) transition-based Buchi automaton of ``formula``."""
    f = parse_formula(str(formula), propositions)
    props = check_propositions(atomic_propositions(f), propositions, f"formula {str(f)!r}")
    return explicit_from_spot(spot_translate(f), props, kind="buchi")


def _is_recurrence(f: spot.formula) -> bool:
    # Manna-Pnueli classes: B(ottom), G(uarantee), S(afety), O(bligation), R(ecurrence),
    # P(ersistence), T(op). A DBA exists iff the class is R or below.
    return spot.mp_class(parse_formula(str(f))) in ("B", "G", "S", "O", "R")


def deterministic_buchi(
    formula: str | spot.formula, propositions: Sequence[str] | None = None
) -> ExplicitAutomaton | None:
    """A deterministic complete transition-based Buchi automaton (marked = accepting) of
    ``formula`` when one exists (Manna-Pnueli class recurrence or below), else ``None``."""
    f = parse_formula(str(formula), propositions)
    props = check_propositions(atomic_propositions(f), propositions, f"formula {str(f)!r}")
    if not _is_recurrence(f):
        return None
    aut = spot_translate(f, "deterministic", "complete")
    if not spot.is_deterministic(aut):
        # Spot only "prefers" determinism; try determinization followed by the DBA check.
        aut = _dba_fallback(f)
        if aut is None:
            return None
    return explicit_from_spot(aut, props, kind="dba")


def _dba_fallback(f: spot.formula):
    """A DBA for a recurrence formula when Spot's direct translation is not deterministic.

    First parity determinization of the Buchi automaton of ``f`` followed by Spot's
    post-processing; if that is not a deterministic Buchi automaton, the dual of a
    deterministic co-Buchi automaton of ``!f`` (``to_dca``; it exists since ``!f`` is a
    persistence property). ``None`` if both fail.
    """

    def ok(a) -> bool:
        return spot.is_deterministic(a) and (a.acc().is_buchi() or a.acc().is_t())

    try:
        det = spot.tgba_determinize(spot_translate(f))
        det = spot.postprocess(det, "deterministic", "Buchi", "complete")
        if ok(det):
            return det
    except RuntimeError:  # pragma: no cover - depends on Spot internals
        pass
    try:
        dca = spot.to_dca(spot_translate(spot.formula.Not(parse_formula(str(f)))))
        if spot.is_deterministic(dca):
            dual = spot.dualize(dca)
            if ok(dual):
                return dual
    except RuntimeError:  # pragma: no cover - depends on Spot internals
        pass
    return None
