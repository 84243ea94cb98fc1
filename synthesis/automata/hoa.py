"""HOA input and output of explicit automata (transition-based Buchi acceptance)."""

from __future__ import annotations

from collections.abc import Sequence

import spot
from spot import buddy

from synthesis.automata.explicit import AutomatonError, ExplicitAutomaton
from synthesis.automata.ltl import FormulaError
from synthesis.automata.translate import explicit_from_spot

_NAME_PREFIX = "abocd:"


def to_hoa(aut: ExplicitAutomaton) -> str:
    """The automaton in the HOA format (transition-based Buchi acceptance ``Inf(0)``).

    The ``name`` header records ``kind``. Several initial states are merged into one fresh
    initial state carrying the union of their transitions (same language in both readings).
    """
    bdict = spot.make_bdd_dict()
    g = spot.make_twa_graph(bdict)
    vars_ = [g.register_ap(p) for p in aut.propositions]
    g.set_buchi()
    g.new_states(aut.n_states)
    letter_bdd = []
    for letter in range(aut.n_letters):
        b = buddy.bddtrue
        for i, v in enumerate(vars_):
            b = b & (buddy.bdd_ithvar(v) if letter >> i & 1 else buddy.bdd_nithvar(v))
        letter_bdd.append(b)

    def add_edges(src: int, rows: Sequence[list[tuple[tuple[int, bool], ...]]]) -> None:
        groups: dict[tuple[int, bool], object] = {}
        for row in rows:
            for letter, ts in enumerate(row):
                for t in ts:
                    prev = groups.get(t)
                    groups[t] = letter_bdd[letter] if prev is None else prev | letter_bdd[letter]
        for (dst, marked), cond in sorted(groups.items(), key=lambda kv: kv[0]):
            g.new_edge(src, dst, cond, [0] if marked else [])

    for q in range(aut.n_states):
        add_edges(q, [aut.edges[q]])
    if len(aut.initial) == 1:
        g.set_init_state(aut.initial[0])
    else:
        init = g.new_state()
        add_edges(init, [aut.edges[q] for q in aut.initial])
        g.set_init_state(init)
    g.set_name(_NAME_PREFIX + aut.kind)
    return g.to_str("hoa")


def from_hoa(text: str, propositions: Sequence[str] | None = None) -> ExplicitAutomaton:
    """Read one automaton in HOA format (Buchi, generalized Buchi or trivial acceptance).

    ``propositions`` defaults to the automaton's APs in their HOA order; a given tuple must
    contain them all. ``AutomatonError`` on malformed or unsupported input.
    """
    if not isinstance(text, str) or not text.strip():
        raise AutomatonError("empty HOA text")
    if "HOA:" not in text:
        raise AutomatonError("not an HOA automaton (no 'HOA:' header)")
    opts = spot.automaton_parser_options()
    opts.raise_errors = True
    opts.ignore_abort = False
    if not text.endswith("\n"):
        text += "\n"
    try:
        parser = spot.automaton_stream_parser(text, "<hoa>", opts)
        res = parser.parse(spot._bdd_dict)
        aut = res.aut
    except (SyntaxError, RuntimeError) as exc:
        raise AutomatonError(f"malformed HOA automaton: {str(exc).strip()}") from None
    if aut is None:
        raise AutomatonError("malformed HOA automaton: no automaton found")
    if propositions is None:
        propositions = tuple(ap.ap_name() for ap in aut.ap())
    name = aut.get_name() or ""
    kind = name[len(_NAME_PREFIX) :] if name.startswith(_NAME_PREFIX) else ""
    if kind not in ("buchi", "dba"):
        kind = "dba" if spot.is_deterministic(aut) else "buchi"
    try:
        return explicit_from_spot(aut, propositions, kind="buchi" if kind != "dba" else "dba")
    except FormulaError as exc:
        raise AutomatonError(str(exc)) from None
