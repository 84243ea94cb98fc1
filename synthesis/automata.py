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

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import spot
from spot import buddy

from synthesis.ltl import FormulaError, atomic_propositions, parse_formula

__all__ = [
    "AutomatonError",
    "ExplicitAutomaton",
    "spot_translate",
    "explicit_from_spot",
    "buchi",
    "universal_cobuchi",
    "strongly_connected_components",
    "scc_csr",
    "deterministic_buchi",
    "Monitor",
    "monitor",
    "accepts_lasso",
    "to_hoa",
    "from_hoa",
    "MAX_PROPOSITIONS",
]

#: Letters are enumerated explicitly; beyond this many propositions that is unreasonable.
MAX_PROPOSITIONS = 16

#: Extra translation options: no simulation-based reductions that must preserve state-based
#: acceptance (the source of Spot 2.13's unsound 'sbacc' output).
_XARGS = "ba-simul=0"


class AutomatonError(ValueError):
    """Malformed or unsupported automaton (HOA text, acceptance condition, propositions)."""


@dataclass
class ExplicitAutomaton:
    """An omega-automaton with letters enumerated explicitly.

    A letter is an int bitmask over ``propositions`` (bit ``i`` = ``propositions[i]`` is true);
    ``propositions`` may be a superset of the formula's propositions (extra ones are don't-cares).
    ``edges[q][letter]`` is the tuple of all transitions ``(q_next, marked)`` of ``q`` on
    ``letter``; ``marked`` = the transition is in the acceptance set (accepting for a Buchi
    reading, rejecting for a universal co-Buchi reading). ``kind`` is ``"buchi"`` (read
    existentially or universally as the user decides) or ``"dba"`` (deterministic Buchi).
    """

    propositions: tuple[str, ...]
    n_states: int
    initial: tuple[int, ...]
    edges: list[list[tuple[tuple[int, bool], ...]]]
    kind: str
    deterministic: bool
    complete: bool

    def __post_init__(self) -> None:
        self.propositions = tuple(self.propositions)
        self.initial = tuple(int(q) for q in self.initial)
        if self.kind not in ("buchi", "dba"):
            raise AutomatonError(
                f"unknown automaton kind {self.kind!r} (expected 'buchi' or 'dba')"
            )
        if len(set(self.propositions)) != len(self.propositions):
            raise AutomatonError(f"duplicate propositions in {self.propositions}")
        if len(self.edges) != self.n_states:
            raise AutomatonError(
                f"edges has {len(self.edges)} rows but the automaton has {self.n_states} states"
            )
        for q in self.initial:
            if not 0 <= q < self.n_states:
                raise AutomatonError(f"initial state {q} out of range 0..{self.n_states - 1}")
        n_letters = self.n_letters
        for q, row in enumerate(self.edges):
            if len(row) != n_letters:
                raise AutomatonError(
                    f"state {q} has transitions for {len(row)} letters, expected {n_letters}"
                )

    @property
    def n_letters(self) -> int:
        return 1 << len(self.propositions)

    def successors(self, q: int, letter: int) -> tuple[tuple[int, bool], ...]:
        """All transitions ``(q_next, marked)`` of state ``q`` on ``letter``."""
        return self.edges[q][letter]

    def letter(self, true_props: Iterable[str]) -> int:
        """The bitmask of the set ``true_props`` (``FormulaError`` on unknown names)."""
        return _letter(self.propositions, true_props)

    def letter_props(self, letter: int) -> frozenset[str]:
        """The set of propositions true in ``letter``."""
        return frozenset(p for i, p in enumerate(self.propositions) if letter >> i & 1)

    @property
    def n_transitions(self) -> int:
        return sum(len(t) for row in self.edges for t in row)


def _letter(propositions: Sequence[str], true_props: Iterable[str]) -> int:
    if isinstance(true_props, str):
        true_props = [true_props]
    index = {p: i for i, p in enumerate(propositions)}
    out = 0
    for p in true_props:
        if p not in index:
            raise FormulaError(
                f"unknown proposition {p!r}; known: {', '.join(propositions) or '(none)'}"
            )
        out |= 1 << index[p]
    return out


# ---------------------------------------------------------------------------------------------
# Spot translation and conversion to explicit letters
# ---------------------------------------------------------------------------------------------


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


def _check_propositions(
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
    props = _check_propositions(aps, propositions, "the automaton")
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
    props = _check_propositions(atomic_propositions(f), propositions, f"formula {str(f)!r}")
    neg = spot.formula.Not(parse_formula(str(f)))
    aut = spot_translate(neg)
    return explicit_from_spot(aut, props, kind="buchi")


def buchi(
    formula: str | spot.formula, propositions: Sequence[str] | None = None
) -> ExplicitAutomaton:
    """A complete (nondeterministic) transition-based Buchi automaton of ``formula``."""
    f = parse_formula(str(formula), propositions)
    props = _check_propositions(atomic_propositions(f), propositions, f"formula {str(f)!r}")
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
    props = _check_propositions(atomic_propositions(f), propositions, f"formula {str(f)!r}")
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


# ---------------------------------------------------------------------------------------------
# Graph helpers and lasso acceptance
# ---------------------------------------------------------------------------------------------


#: Graphs with at least this many nodes go through the compiled CSR routine.
SCC_COMPILED_MIN_NODES = 20000


def strongly_connected_components(n: int, adj: Sequence[Sequence[int]]) -> np.ndarray:
    """Component id (int64 array) of each of the ``n`` nodes; ``adj[v]`` are the successors of
    ``v``. Iterative Tarjan; components are numbered in reverse topological order (a component's
    successors have smaller ids). Large graphs use a numba-compiled version on CSR arrays."""
    if n >= SCC_COMPILED_MIN_NODES:
        lengths = np.fromiter((len(a) for a in adj), dtype=np.int64, count=n)
        ptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(lengths, out=ptr[1:])
        idx = np.fromiter(itertools.chain.from_iterable(adj), dtype=np.int64, count=int(ptr[-1]))
        return scc_csr(ptr, idx)
    return _scc_python(n, adj)


def scc_csr(ptr: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``strongly_connected_components`` for a graph in CSR form: the successors of ``v`` are
    ``idx[ptr[v]:ptr[v + 1]]`` (numba-compiled iterative Tarjan, same numbering)."""
    ptr = np.ascontiguousarray(ptr, dtype=np.int64)
    idx = np.ascontiguousarray(idx, dtype=np.int64)
    n = len(ptr) - 1
    if n < 0:
        raise ValueError("CSR pointer array must not be empty")
    if len(idx) and (idx.min() < 0 or idx.max() >= n):
        raise ValueError(f"CSR successor index out of range 0..{n - 1}")
    return _scc_csr_kernel()(ptr, idx)


_SCC_KERNEL = None


def _scc_csr_kernel():
    global _SCC_KERNEL
    if _SCC_KERNEL is None:
        import numba

        @numba.njit(cache=True)
        def kernel(ptr, idx):  # pragma: no cover - compiled
            n = len(ptr) - 1
            index = np.full(n, -1, np.int64)
            low = np.zeros(n, np.int64)
            comp = np.full(n, -1, np.int64)
            on_stack = np.zeros(n, np.bool_)
            stack = np.empty(n, np.int64)
            sp = 0
            work_v = np.empty(n, np.int64)
            work_i = np.empty(n, np.int64)
            wp = 0
            counter = 0
            n_comp = 0
            for root in range(n):
                if index[root] >= 0:
                    continue
                index[root] = counter
                low[root] = counter
                counter += 1
                stack[sp] = root
                sp += 1
                on_stack[root] = True
                work_v[0] = root
                work_i[0] = ptr[root]
                wp = 1
                while wp > 0:
                    v = work_v[wp - 1]
                    i = work_i[wp - 1]
                    if i < ptr[v + 1]:
                        work_i[wp - 1] = i + 1
                        w = idx[i]
                        if index[w] < 0:
                            index[w] = counter
                            low[w] = counter
                            counter += 1
                            stack[sp] = w
                            sp += 1
                            on_stack[w] = True
                            work_v[wp] = w
                            work_i[wp] = ptr[w]
                            wp += 1
                        elif on_stack[w] and index[w] < low[v]:
                            low[v] = index[w]
                        continue
                    wp -= 1
                    if wp > 0:
                        u = work_v[wp - 1]
                        if low[v] < low[u]:
                            low[u] = low[v]
                    if low[v] == index[v]:
                        while True:
                            sp -= 1
                            w = stack[sp]
                            on_stack[w] = False
                            comp[w] = n_comp
                            if w == v:
                                break
                        n_comp += 1
            return comp

        _SCC_KERNEL = kernel
    return _SCC_KERNEL


def _scc_python(n: int, adj: Sequence[Sequence[int]]) -> np.ndarray:
    index = [-1] * n
    low = [0] * n
    comp = [-1] * n
    on_stack = [False] * n
    stack: list[int] = []
    counter = 0
    n_comp = 0
    for root in range(n):
        if index[root] >= 0:
            continue
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        work_v = [root]
        work_i = [0]
        while work_v:
            v = work_v[-1]
            i = work_i[-1]
            succ = adj[v]
            if i < len(succ):
                work_i[-1] = i + 1
                w = succ[i]
                if index[w] < 0:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack[w] = True
                    work_v.append(w)
                    work_i.append(0)
                elif on_stack[w] and index[w] < low[v]:
                    low[v] = index[w]
                continue
            work_v.pop()
            work_i.pop()
            if work_v:
                u = work_v[-1]
                if low[v] < low[u]:
                    low[u] = low[v]
            if low[v] == index[v]:
                while True:
                    w = stack.pop()
                    on_stack[w] = False
                    comp[w] = n_comp
                    if w == v:
                        break
                n_comp += 1
    return np.asarray(comp, dtype=np.int64)


def accepts_lasso(
    aut: ExplicitAutomaton,
    prefix_letters: Sequence[int],
    cycle_letters: Sequence[int],
    universal: bool = False,
) -> bool:
    """Whether ``aut`` accepts the lasso word ``prefix . cycle^omega`` (letters as bitmasks).

    ``universal=False``: Buchi reading (some run visits marked transitions infinitely often).
    ``universal=True``: universal co-Buchi reading (every run visits marked transitions only
    finitely often) -- the complement of the Buchi reading on the same structure.
    """
    if len(cycle_letters) == 0:
        raise ValueError("the cycle of a lasso word must not be empty")
    word = [int(x) for x in prefix_letters] + [int(x) for x in cycle_letters]
    for x in word:
        if not 0 <= x < aut.n_letters:
            raise ValueError(f"letter {x} out of range 0..{aut.n_letters - 1}")
    n_pos = len(word)
    loop = len(prefix_letters)
    ns = aut.n_states

    def node(pos: int, q: int) -> int:
        return pos * ns + q

    # Reachable part of the product (lasso position x state).
    adj: dict[int, list[tuple[int, bool]]] = {}
    frontier = [node(0, q) for q in aut.initial]
    seen = set(frontier)
    while frontier:
        v = frontier.pop()
        pos, q = divmod(v, ns)
        npos = pos + 1 if pos + 1 < n_pos else loop
        out = [(node(npos, q2), m) for q2, m in aut.successors(q, word[pos])]
        adj[v] = out
        for w, _ in out:
            if w not in seen:
                seen.add(w)
                frontier.append(w)
    nodes = sorted(seen)
    idx = {v: i for i, v in enumerate(nodes)}
    small_adj = [[idx[w] for w, _ in adj[v]] for v in nodes]
    comp = strongly_connected_components(len(nodes), small_adj)
    buchi_accepts = any(m and comp[idx[v]] == comp[idx[w]] for v in nodes for w, m in adj[v])
    return (not buchi_accepts) if universal else buchi_accepts


# ---------------------------------------------------------------------------------------------
# Monitor (reward machine)
# ---------------------------------------------------------------------------------------------


class Monitor:
    """A reward machine: a deterministic complete Buchi automaton as arrays.

    - ``next_state`` (int, ``n_states x n_letters``) and ``accepting`` (bool, same shape: the
      transition is accepting);
    - ``violating`` (bool, ``n_states``): no accepting transition can be taken infinitely often
      any more, i.e. the task is violated on every continuation;
    - ``distance`` (float, ``n_states``): the least number of letters until an accepting
      transition whose target is not violating is taken (counting the letter of that
      transition, so it is ``>= 1``); ``inf`` for violating states.
    """

    def __init__(self, automaton: ExplicitAutomaton) -> None:
        if not (automaton.deterministic and automaton.complete and len(automaton.initial) == 1):
            raise AutomatonError("a monitor needs a deterministic complete automaton")
        self.automaton = automaton
        self.propositions = automaton.propositions
        self.initial = int(automaton.initial[0])
        self.n_states = automaton.n_states
        self.n_letters = automaton.n_letters
        ns, nl = self.n_states, self.n_letters
        table = np.asarray(automaton.edges, dtype=np.int64).reshape(ns, nl, 2)
        self.next_state = np.ascontiguousarray(table[:, :, 0])
        self.accepting = table[:, :, 1].astype(bool)
        adj = [sorted(set(self.next_state[q].tolist())) for q in range(ns)]
        comp = strongly_connected_components(ns, adj)
        # An accepting transition inside an SCC lies on a cycle.
        good = self.accepting & (comp[self.next_state] == comp[:, None])
        alive = good.any(axis=1)
        # Backward reachability to the sources of good transitions.
        pred: list[list[int]] = [[] for _ in range(ns)]
        for q in range(ns):
            for q2 in adj[q]:
                pred[q2].append(q)
        frontier = np.flatnonzero(alive).tolist()
        while frontier:
            v = frontier.pop()
            for u in pred[v]:
                if not alive[u]:
                    alive[u] = True
                    frontier.append(u)
        self.violating = ~alive
        target = self.accepting & alive[self.next_state]
        dist = np.full(ns, np.inf)
        for _ in range(ns + 1):
            cand = np.where(target, 1.0, 1.0 + dist[self.next_state])
            new = cand.min(axis=1) if nl else dist
            new[self.violating] = np.inf
            if np.array_equal(new, dist):
                break
            dist = new
        self.distance = dist

    def step(self, state: int, letter: int) -> tuple[int, bool]:
        """``(next state, whether the transition taken is accepting)``."""
        return int(self.next_state[state, letter]), bool(self.accepting[state, letter])

    def letter(self, true_props: Iterable[str]) -> int:
        """The bitmask of the set of true propositions ``true_props``."""
        return _letter(self.propositions, true_props)

    def __repr__(self) -> str:
        return (
            f"Monitor(n_states={self.n_states}, propositions={self.propositions}, "
            f"initial={self.initial})"
        )


def monitor(formula: str | spot.formula, propositions: Sequence[str] | None = None) -> Monitor:
    """The reward machine of ``formula`` (``FormulaError`` if it has no deterministic Buchi
    automaton, i.e. is not a recurrence property)."""
    aut = deterministic_buchi(formula, propositions)
    if aut is None:
        raise FormulaError(
            f"formula {str(formula)!r} has no deterministic Buchi automaton (it is not a "
            "recurrence property, e.g. it contains F G), so it cannot be used as a monitor"
        )
    return Monitor(aut)


# ---------------------------------------------------------------------------------------------
# HOA input/output
# ---------------------------------------------------------------------------------------------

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
