"""Bounded synthesis (Schewe and Finkbeiner 2007) with a SAT solver: engine ``"sat"``.

The engine searches, for ``n = 1, 2, ...``, a deterministic model with ``n`` states that reads
an observation ``y`` and chooses an action ``u`` (Mealy; or Moore, where the action is chosen
before the observation is read), such that every run of a universal co-Buchi automaton over
the letters ``(y, u)`` visits rejecting transitions only finitely often (a *game UCA*,
:class:`GameUCA`). The ABoCD product of Def. 3 (:mod:`synthesis.product`) and plain LTL
synthesis (:mod:`synthesis.ltlsynt`) both run on this core.

Encoding for a bound ``n`` (variables):

- ``tau[z, y, z']``: the model moves from ``z`` on ``y`` to ``z'`` (at least one is true; if
  several are, the constraints hold for all of them and extraction picks the first);
- ``out[z, y]`` (Mealy) or ``out[z]`` (Moore): the action in binary, ``ceil(log2 |U|)`` bits;
- ``lam[q, z]``: the pair (automaton state, model state) is annotated (may be visited);
- ``rank[q, z]``: a bit vector, only for states in a strongly connected component of the
  automaton graph that contains a rejecting transition.

Constraints: initial pairs are annotated; for every annotated ``(q, z)``, every observation
``y`` possible in ``q``, every successor ``z'`` and every transition ``(q', rej)`` of ``q`` on
``(y, out)``: ``(q', z')`` is annotated, and if ``q'`` lies in the same ranked component,
``rank(q', z') >= rank(q, z)``, strictly when ``rej``. Transitions into a *bad* state (one
whose every letter loops back rejecting, e.g. the sink of Def. 3) are forbidden outright.
Transitions that share a target are merged over the actions into cubes over the action bits
(one clause per cube instead of one per action). Automaton states from which no bad state and
no rejecting cycle is reachable impose nothing and are dropped.

Rank width: in a valid annotation the annotated pairs of one component ``S`` carry no cycle
through a rejecting transition, so the number of rejecting transitions on any path inside ``S``
is at most ``|R_S| * n``, ``R_S`` the targets of rejecting transitions in ``S`` (two rejecting
transitions with the same target pair would close such a cycle). Ranks in ``0..|R_S| * n``,
i.e. ``bit_length(|R_S| * n)`` bits, therefore never miss an ``n``-state solution.

Compaction: transitions that need no rank go through arrival variables ``arr[z, y, q']``
(``lam(q, z) & out in cube -> arr``, ``arr & tau(z, y, z') -> lam(q', z')``), so their cost
is ``n * (sources) + n^2 * (distinct (y, q'))`` instead of ``n^2 * (sources x targets)``.

Search: ``n`` grows by one per bound on one incremental solver (new clauses mention the new
model state only; the at-least-one successor clauses of bound ``n`` carry an activation
literal assumed false only for that bound; the rank width is sized for ``max_states``).
Model states are kept in breadth-first order (symmetry breaking, :meth:`Encoding._bfs_order`).

Size: with ``A`` distinct arrivals ``(y, q')``, ``T`` ranked state pairs ``(q, q', rej)``
inside components and ``w`` the rank width, bound ``n`` has about
``n * (transition cubes) + n^2 * (A + T * (3 w + 1))`` clauses: quadratic in ``n``, linear in
the automaton (whose size is exponential in the formula) and, for Def. 3, in the product of
the system and the automaton.

Timeouts interrupt the solver (``Solver.interrupt``), which pysat supports for the Glucose
and MiniSat families but not for CaDiCaL: hence the default ``glucose42``.
"""

from __future__ import annotations

import threading
import time
from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from pysat.solvers import Solver

from synthesis.automata import strongly_connected_components, universal_cobuchi
from synthesis.finite_system import FiniteSystem
from synthesis.mealy import MealyMachine
from synthesis.product import ProductUCA, product_uca
from synthesis.result import SynthesisResult

__all__ = [
    "GameUCA",
    "BoundedEncoder",
    "BoundResult",
    "Encoding",
    "check_model",
    "game_from_product",
    "search",
    "full_information_dual",
    "solve",
    "DEFAULT_SOLVER",
]

DEFAULT_SOLVER = "glucose42"  # supports interrupts (the timeout); CaDiCaL in pysat does not
Transition = tuple[int, bool]


@dataclass
class GameUCA:
    """A universal co-Buchi automaton over (observation, action) letters.

    ``delta(q, y, u)`` lists the transitions ``(q', rejecting)``; an empty list kills the run
    (it is accepted). ``possible(q, y)`` says whether observation ``y`` can occur in ``q``
    (in the closed loop; used to leave impossible entries of the controller undefined and
    to skip letters that kill the run anyway). ``y_independent`` lets the preparation share
    the transitions of a state across its possible observations (Def. 3's product).
    """

    n_states: int
    initial: tuple[int, ...]
    n_observations: int
    n_actions: int
    delta: Callable[[int, int, int], Sequence[Transition]]
    possible: Callable[[int, int], bool]
    name: str = ""
    y_independent: bool = False  # delta(q, y, u) is the same for every y possible in q


def game_from_product(prod: ProductUCA) -> GameUCA:
    """The product UCA of Def. 3 as a game UCA: observations ``y``, actions ``u``."""
    return GameUCA(
        n_states=prod.n_states,
        initial=tuple(prod.initial),
        n_observations=prod.n_observations,
        n_actions=prod.n_inputs,
        delta=prod.delta,
        possible=prod.possible,
        name="product",
        y_independent=True,
    )


# ---------------------------------------------------------------------------------------------
# Cubes over the action bits
# ---------------------------------------------------------------------------------------------

Cube = tuple[int, int]  # (mask, value): the bits in mask equal value


@lru_cache(maxsize=65536)
def cube_cover(on: frozenset[int], dc: frozenset[int], nbits: int) -> tuple[Cube, ...]:
    """A small set of cubes whose union contains ``on`` and lies within ``on | dc``
    (prime implicants by merging, then a greedy cover)."""
    if not on:
        return ()
    full = (1 << nbits) - 1
    allowed = on | dc
    if len(allowed) == 1 << nbits:
        return ((0, 0),)
    level = {(full, v) for v in allowed}
    primes: set[Cube] = set()
    while level:
        nxt: set[Cube] = set()
        merged: set[Cube] = set()
        for mask, val in level:
            for i in range(nbits):
                b = 1 << i
                if mask & b and not val & b:
                    other = (mask, val | b)
                    if other in level:
                        nxt.add((mask & ~b, val))
                        merged.add((mask, val))
                        merged.add(other)
        primes |= level - merged
        level = nxt

    def covers(c: Cube, v: int) -> bool:
        return v & c[0] == c[1]

    todo = set(on)
    chosen: list[Cube] = []
    plist = sorted(primes, key=lambda c: (bin(c[0]).count("1"), c))
    while todo:
        best = max(plist, key=lambda c: sum(1 for v in todo if covers(c, v)))
        chosen.append(best)
        todo = {v for v in todo if not covers(best, v)}
    return tuple(chosen)


def _neg_cube(bits: Sequence[int], cube: Cube) -> list[int]:
    """Literals that are all false exactly when the action bits equal the cube."""
    mask, val = cube
    return [(-bits[i] if val >> i & 1 else bits[i]) for i in range(len(bits)) if mask >> i & 1]


# ---------------------------------------------------------------------------------------------
# The n-independent preparation
# ---------------------------------------------------------------------------------------------


@dataclass
class _StateTrans:
    y: int
    groups: list[tuple[int, bool, tuple[Cube, ...]]]  # (q', rej, cubes)
    bad_cubes: tuple[Cube, ...]


@dataclass
class BoundResult:
    """The outcome of one bound ``n``."""

    n: int
    status: str  # "sat", "unsat", "timeout", "too_large"
    mealy: MealyMachine | None
    stats: dict[str, object] = field(default_factory=dict)


class BoundedEncoder:
    """Prepares a game UCA once and encodes / solves it for any bound ``n``."""

    def __init__(
        self,
        game: GameUCA,
        *,
        moore: bool = False,
        solver: str = DEFAULT_SOLVER,
        factor: bool = True,
        symmetry: bool = True,
    ):
        t0 = time.perf_counter()
        self.game = game
        self.factor = factor
        self.symmetry = symmetry
        self.moore = moore
        self.solver_name = solver
        self.nbits = max(0, (game.n_actions - 1).bit_length())
        self.invalid = frozenset(range(game.n_actions, 1 << self.nbits))
        self._explore()
        self.prepare_seconds = time.perf_counter() - t0

    # -- preparation ------------------------------------------------------------------------
    def _explore(self) -> None:
        g = self.game
        nu = g.n_actions
        reach: list[int] = []
        seen: set[int] = set()
        stack = list(dict.fromkeys(g.initial))
        seen.update(stack)
        raw: dict[int, list[tuple[int, dict[Transition, set[int]]]]] = {}
        while stack:
            q = stack.pop()
            reach.append(q)
            rows = []
            shared: dict[Transition, set[int]] | None = None
            for y in range(g.n_observations):
                if not g.possible(q, y):
                    continue
                if shared is not None:
                    rows.append((y, shared))
                    continue
                tmap: dict[Transition, set[int]] = {}
                for u in range(nu):
                    for t in g.delta(q, y, u):
                        tmap.setdefault((int(t[0]), bool(t[1])), set()).add(u)
                        if t[0] not in seen:
                            seen.add(t[0])
                            stack.append(t[0])
                rows.append((y, tmap))
                if g.y_independent:
                    shared = tmap
            raw[q] = rows
        self.reachable = sorted(reach)
        # bad: some observation possible, and every possible letter loops back rejecting
        bad = set()
        for q, rows in raw.items():
            if rows and all(len(tm.get((q, True), ())) == nu for _, tm in rows):
                bad.add(q)
        self.bad = bad
        self.initial_bad = any(q in bad for q in g.initial)
        # graph over the non-bad reachable states
        good = [q for q in self.reachable if q not in bad]
        gidx = {q: i for i, q in enumerate(good)}
        adj: list[list[int]] = [[] for _ in good]
        for q in good:
            succ = {t[0] for _, tm in raw[q] for t in tm if t[0] in gidx}
            adj[gidx[q]] = sorted(gidx[s] for s in succ)
        comp = strongly_connected_components(len(good), adj) if good else np.zeros(0, np.int64)
        # seeds: states with a transition into bad, or a rejecting transition inside an SCC
        seeds = set()
        ranked_comps: set[int] = set()
        for q in good:
            c = comp[gidx[q]]
            for _, tm in raw[q]:
                for q2, rej in tm:
                    if q2 in bad:
                        seeds.add(q)
                    elif rej and comp[gidx[q2]] == c:
                        seeds.add(q)
                        ranked_comps.add(int(c))
        pred: list[list[int]] = [[] for _ in good]
        for i, succ in enumerate(adj):
            for j in succ:
                pred[j].append(i)
        live = {gidx[q] for q in seeds}
        frontier = list(live)
        while frontier:
            v = frontier.pop()
            for u in pred[v]:
                if u not in live:
                    live.add(u)
                    frontier.append(u)
        self.live = sorted(good[i] for i in live)
        self.live_index = {q: i for i, q in enumerate(self.live)}
        # ranked components: width parameter |R_S| (targets of internal rejecting edges)
        targets: dict[int, set[int]] = {c: set() for c in ranked_comps}
        for q in self.live:
            c = int(comp[gidx[q]])
            if c not in ranked_comps:
                continue
            for _, tm in raw[q]:
                for q2, rej in tm:
                    if rej and q2 in gidx and int(comp[gidx[q2]]) == c:
                        targets[c].add(q2)
        self.comp_of = {q: int(comp[gidx[q]]) for q in self.live}
        self.ranked_comps = ranked_comps
        self.rank_targets = {c: len(s) for c, s in targets.items()}
        # transitions per live state, merged into cubes
        self.trans: dict[int, list[_StateTrans]] = {}
        self.relevant_y: set[int] = set()
        n_groups = 0
        n_cubes = 0
        for q in self.live:
            lst = []
            memo: dict[int, tuple[list, tuple[Cube, ...]]] = {}
            for y, tm in raw[q]:
                if id(tm) in memo:
                    groups, bad_cubes = memo[id(tm)]
                    if groups or bad_cubes:
                        lst.append(_StateTrans(y, groups, bad_cubes))
                        self.relevant_y.add(y)
                    continue
                bad_us = frozenset(
                    u for (q2, _), us in tm.items() if q2 in bad for u in us
                )
                bad_cubes = cube_cover(bad_us, self.invalid, self.nbits)
                dc = self.invalid | bad_us
                groups = []
                for (q2, rej), us in sorted(tm.items()):
                    if q2 in bad or q2 not in self.live_index:
                        continue
                    us2 = frozenset(us) - bad_us
                    if not us2:
                        continue
                    cubes = cube_cover(us2, dc, self.nbits)
                    groups.append((q2, rej, cubes))
                    n_groups += 1
                    n_cubes += len(cubes)
                memo[id(tm)] = (groups, bad_cubes)
                if groups or bad_cubes:
                    lst.append(_StateTrans(y, groups, bad_cubes))
                    self.relevant_y.add(y)
            self.trans[q] = lst
        self.n_groups = n_groups
        self.n_cubes = n_cubes
        self._raw = raw

    def summary(self) -> dict[str, object]:
        return {
            "reachable_states": len(self.reachable),
            "live_states": len(self.live),
            "bad_states": len(self.bad),
            "ranked_components": len(self.ranked_comps),
            "ranked_states": sum(1 for q in self.live if self.comp_of[q] in self.ranked_comps),
            "transition_groups": self.n_groups,
            "cubes": self.n_cubes,
            "action_bits": self.nbits,
            "prepare_seconds": round(self.prepare_seconds, 4),
        }

    def rank_width(self, comp: int, n: int) -> int:
        return max(1, (self.rank_targets[comp] * n).bit_length())

    def predicted_clauses(self, n: int, factor: bool = True) -> int:
        """The number of transition and rank clauses for bound ``n`` (an estimate: it leaves
        out the few clauses on the model's own variables)."""
        total = 0
        arrivals: set[tuple[int, int]] = set()
        rank_pairs: set[tuple[int, int, bool]] = set()
        for q in self.live:
            cq = self.comp_of[q]
            for st in self.trans[q]:
                total += n * len(st.bad_cubes)
                for q2, rej, cubes in st.groups:
                    internal = self.comp_of.get(q2) == cq and cq in self.ranked_comps
                    if factor and not internal:
                        total += n * len(cubes)
                        arrivals.add((st.y, q2))
                    else:
                        total += n * n * len(cubes)
                    if internal:
                        rank_pairs.add((q, q2, rej))
        total += n * n * len(arrivals)
        for q, _q2, _rej in rank_pairs:
            total += n * n * (3 * self.rank_width(self.comp_of[q], n) + 1)
        return total

    # -- encoding ---------------------------------------------------------------------------
    def solve(
        self, n: int, *, deadline: float | None = None, max_clauses: int | None = None
    ) -> BoundResult:
        """Encode bound ``n`` from scratch (rank width sized for ``n``) and solve it."""
        if self.initial_bad:
            return _initial_bad(n)
        if max_clauses is not None:
            est = self.predicted_clauses(n, self.factor)
            if est > max_clauses:
                return BoundResult(n, "too_large", None, {"n": n, "predicted_clauses": est})
        enc = Encoding(self, width_states=n, factor=self.factor, symmetry=self.symmetry)
        try:
            for _ in range(n):
                if not enc.add_state(deadline):
                    return enc.timeout_result("encoding")
            return enc.solve(deadline)
        finally:
            enc.close()

    def _restrict(self, mealy: MealyMachine) -> MealyMachine:
        """Mark entries never reached in the closed loop with -1 and drop unreachable memory."""
        g = self.game
        used = np.zeros((mealy.n_states, g.n_observations), dtype=bool)
        seen = {(q, 0) for q in g.initial}
        stack = list(seen)
        while stack:
            q, z = stack.pop()
            for y in range(g.n_observations):
                if not g.possible(q, y):
                    continue
                used[z, y] = True
                u = int(mealy.action[z, y])
                z2 = int(mealy.next_state[z, y])
                for q2, _ in g.delta(q, y, u):
                    if (q2, z2) not in seen:
                        seen.add((q2, z2))
                        stack.append((q2, z2))
        zs = sorted({z for _, z in seen})
        zmap = {z: i for i, z in enumerate(zs)}
        action = np.full((len(zs), g.n_observations), -1, dtype=np.int64)
        nxt = np.full((len(zs), g.n_observations), -1, dtype=np.int64)
        for z in zs:
            for y in range(g.n_observations):
                if used[z, y]:
                    action[zmap[z], y] = mealy.action[z, y]
                    nxt[zmap[z], y] = zmap[int(mealy.next_state[z, y])]
        return MealyMachine(len(zs), g.n_observations, zmap[0], action, nxt)


def _initial_bad(n: int) -> BoundResult:
    return BoundResult(n, "unsat", None, {"n": n, "variables": 0, "clauses": 0,
                                          "note": "an initial state is a rejecting sink"})


class Encoding:
    """The SAT encoding of a :class:`BoundedEncoder`'s game, grown one model state at a time.

    ``add_state()`` adds model state ``n`` (its variables and every clause that mentions it as
    source or target); the at-least-one successor clauses of the bound ``n`` carry an
    activation literal that is assumed false only while solving that bound, so one solver
    keeps its learnt clauses across bounds. The rank width is fixed up front for
    ``width_states`` model states (enough for every bound up to it).
    """

    def __init__(
        self,
        prep: BoundedEncoder,
        *,
        width_states: int,
        factor: bool = True,
        symmetry: bool = True,
    ):
        self.prep = prep
        self.factor = factor
        self.symmetry = symmetry
        self.t_edge: dict[tuple[int, int], int] = {}
        self.parent: dict[tuple[int, int], int] = {}
        self.first: dict[tuple[int, int, int], int] = {}
        self.arrive: dict[tuple[int, int, int], int] = {}
        self.arrive_by_z: dict[int, list[tuple[int, int, int]]] = defaultdict(list)
        self.width_states = max(1, width_states)
        self.solver = Solver(name=prep.solver_name)
        self.nv = 0
        self.n_clauses = 0
        self.n = 0
        self.ys = sorted(prep.relevant_y)
        self.tau: dict[tuple[int, int, int], int] = {}
        self.out: dict[tuple[int, int], list[int]] = {}
        self.lam: dict[tuple[int, int], int] = {}
        self.rank: dict[tuple[int, int], list[int]] = {}
        self.edge_vars: dict[tuple[int, int, int, int, bool], int] = {}
        self.act: list[int] = []
        self.invalid_cubes = (
            cube_cover(prep.invalid, frozenset(), prep.nbits) if prep.invalid else ()
        )
        self.t_encode = 0.0
        self.t_solve = 0.0
        self.widths = {c: max(1, (prep.rank_targets[c] * self.width_states).bit_length())
                       for c in prep.ranked_comps}

    def close(self) -> None:
        if self.solver is not None:
            self.solver.delete()
            self.solver = None

    def _new(self) -> int:
        self.nv += 1
        return self.nv

    def _add(self, cl: list[int]) -> None:
        self.solver.add_clause(cl)
        self.n_clauses += 1

    def _edge(self, q: int, z: int, q2: int, z2: int, rej: bool) -> int:
        key = (q, z, q2, z2, rej)
        e = self.edge_vars.get(key)
        if e is not None:
            return e
        e = self._new()
        self.edge_vars[key] = e
        self._add([-e, self.lam[q2, z2]])
        a = self.rank[q2, z2]  # must be >= (or >) b, most significant bit last in the list
        b = self.rank[q, z]
        s = e
        for i in range(len(a) - 1, -1, -1):
            self._add([-s, a[i], -b[i]])
            if i > 0:
                s2 = self._new()
                self._add([-s, a[i], s2])
                self._add([-s, -b[i], s2])
                s = s2
            elif rej:
                self._add([-s, a[i]])
                self._add([-s, -b[i]])
        return e

    def _transitions(self, q: int, z: int, targets: Sequence[int], new_source: bool) -> None:
        """Clauses for annotated (q, z) moving to the memory states ``targets``.

        With ``factor``, transitions that need no rank go through arrival variables
        ``arr[z, y, q']`` ("q' is entered after memory z read y"): ``lam(q, z) & out in cube
        -> arr`` once per source (``new_source``), and ``arr & tau(z, y, z') -> lam(q', z')``
        once per arrival and target (added in :meth:`add_state`).
        """
        prep = self.prep
        cq = prep.comp_of[q]
        ranked_q = cq in prep.ranked_comps
        lq = -self.lam[q, z]
        for st in prep.trans[q]:
            bits = self.out[z, st.y]
            for q2, rej, cubes in st.groups:
                internal = ranked_q and prep.comp_of[q2] == cq
                negs = [_neg_cube(bits, c) for c in cubes]
                if self.factor and not internal:
                    if new_source:
                        key = (z, st.y, q2)
                        a = self.arrive.get(key)
                        if a is None:
                            a = self._new()
                            self.arrive[key] = a
                            self.arrive_by_z[z].append((st.y, q2, a))
                        for nc in negs:
                            self._add([lq, *nc, a])
                    continue
                for z2 in targets:
                    if internal and q2 == q and z2 == z:
                        if not rej:
                            continue  # lam(q, z) -> lam(q, z): trivial
                        target = None
                    elif internal:
                        target = self._edge(q, z, q2, z2, rej)
                    else:
                        target = self.lam[q2, z2]
                    head = [lq, -self.tau[z, st.y, z2]]
                    for nc in negs:
                        cl = head + nc
                        if target is not None:
                            cl.append(target)
                        self._add(cl)

    def add_state(self, deadline: float | None = None) -> bool:
        """Add model state ``self.n``; ``False`` if the deadline passed while encoding."""
        t0 = time.perf_counter()
        prep = self.prep
        m = self.n
        self.n += 1
        n = self.n
        if n > self.width_states:
            raise ValueError(f"rank width was sized for {self.width_states} model states")
        for q in prep.live:
            self.lam[q, m] = self._new()
            c = prep.comp_of[q]
            if c in prep.ranked_comps:
                self.rank[q, m] = [self._new() for _ in range(self.widths[c])]
        if prep.moore:
            bits = [self._new() for _ in range(prep.nbits)]
            for y in self.ys:
                self.out[m, y] = bits
            for c in self.invalid_cubes:
                self._add(_neg_cube(bits, c))
        else:
            for y in self.ys:
                bits = [self._new() for _ in range(prep.nbits)]
                self.out[m, y] = bits
                for c in self.invalid_cubes:
                    self._add(_neg_cube(bits, c))
        for z in range(n):
            for y in self.ys:
                if z == m:
                    for z2 in range(n):
                        self.tau[m, y, z2] = self._new()
                else:
                    self.tau[z, y, m] = self._new()
        act = self._new()
        self.act.append(act)
        for z in range(n):
            for y in self.ys:
                self._add([self.tau[z, y, z2] for z2 in range(n)] + [act])
        if m == 0:
            for q0 in dict.fromkeys(prep.game.initial):
                if q0 in prep.live_index:
                    self._add([self.lam[q0, 0]])
        elif self.symmetry and self.ys:
            self._bfs_order(m)
        for k, q in enumerate(prep.live):
            for st in prep.trans[q]:
                if st.bad_cubes:
                    bits = self.out[m, st.y]
                    for c in st.bad_cubes:
                        self._add([-self.lam[q, m], *_neg_cube(bits, c)])
            self._transitions(q, m, range(n), True)  # from the new state to all
            for z in range(m):
                self._transitions(q, z, (m,), False)  # from the old states to the new one
            if deadline is not None and k % 256 == 255 and time.perf_counter() > deadline:
                self.t_encode += time.perf_counter() - t0
                return False
        if self.factor:
            for z in range(n):
                z2s = range(n) if z == m else (m,)
                for y, q2, a in self.arrive_by_z[z]:
                    for z2 in z2s:
                        self._add([-a, -self.tau[z, y, z2], self.lam[q2, z2]])
        self.t_encode += time.perf_counter() - t0
        return True

    def _bfs_order(self, j: int) -> None:
        """Symmetry breaking: model states are numbered in breadth-first order of discovery
        from state 0 (observations in increasing order), as in SAT-based DFA identification.

        Any model can be renumbered so; one with an unreachable state is matched by a smaller
        model (found at an earlier bound) or by one where a bisimilar copy is made reachable,
        so no bound loses a solution. Only constraints about states ``<= j`` are added, which
        keeps the encoding incremental.
        """
        ys = self.ys
        tau = self.tau
        # t[i, j]: some observation leads from i to j
        for i in range(j):
            t = self._new()
            self.t_edge[i, j] = t
            lits = [tau[i, y, j] for y in ys]
            for v in lits:
                self._add([-v, t])
            self._add([-t, *lits])
        # p[j, i]: i is the BFS parent of j (the smallest state with an edge into j)
        for i in range(j):
            p = self._new()
            self.parent[j, i] = p
            t = self.t_edge[i, j]
            self._add([-p, t])
            for k in range(i):
                self._add([-p, -self.t_edge[k, j]])
            self._add([p, -t, *[self.t_edge[k, j] for k in range(i)]])
        self._add([self.parent[j, i] for i in range(j)])
        # first-edge symbols: f[i, j, y] = tau(i, y, j) and no smaller observation does it
        for i in range(j):
            for a, y in enumerate(ys):
                f = self._new()
                self.first[i, j, y] = f
                self._add([-f, tau[i, y, j]])
                for y2 in ys[:a]:
                    self._add([-f, -tau[i, y2, j]])
                self._add([f, -tau[i, y, j], *[tau[i, y2, j] for y2 in ys[:a]]])
        if j >= 2:
            # parents do not decrease: parent(j) >= parent(j - 1)
            for i in range(j - 1):
                for k in range(i):
                    self._add([-self.parent[j - 1, i], -self.parent[j, k]])
            # same parent: the first observation into j - 1 is smaller than into j
            for i in range(j - 1):
                for a, y in enumerate(ys):
                    for y2 in ys[:a]:
                        self._add([-self.parent[j - 1, i], -self.parent[j, i],
                                   -self.first[i, j - 1, y], -self.first[i, j, y2]])

    def stats(self) -> dict[str, object]:
        return {
            "n": self.n,
            "variables": self.nv,
            "clauses": self.n_clauses,
            "rank_edges": len(self.edge_vars),
            "arrivals": len(self.arrive),
            "encode_seconds": round(self.t_encode, 4),
        }

    def timeout_result(self, phase: str) -> BoundResult:
        st = self.stats()
        st["phase"] = phase
        return BoundResult(self.n, "timeout", None, st)

    def solve(self, deadline: float | None = None) -> BoundResult:
        """Solve the current bound ``n`` (activation literal of bound ``n`` assumed false)."""
        prep = self.prep
        g = prep.game
        n = self.n
        stats = self.stats()
        t1 = time.perf_counter()
        timer = None
        if deadline is not None:
            left = deadline - t1
            if left <= 0:
                stats["phase"] = "encoding"
                return BoundResult(n, "timeout", None, stats)
            timer = threading.Timer(left, self.solver.interrupt)
            timer.daemon = True
            timer.start()
        assumptions = [-self.act[-1]]
        try:
            if timer is not None:
                ok = self.solver.solve_limited(assumptions=assumptions, expect_interrupt=True)
            else:
                ok = self.solver.solve(assumptions=assumptions)
        finally:
            if timer is not None:
                timer.cancel()
        dt = time.perf_counter() - t1
        self.t_solve += dt
        stats["solve_seconds"] = round(dt, 4)
        if ok is None:
            self.solver.clear_interrupt()
            stats["phase"] = "solving"
            return BoundResult(n, "timeout", None, stats)
        if not ok:
            return BoundResult(n, "unsat", None, stats)
        model = self.solver.get_model()
        truth = np.zeros(self.nv + 1, dtype=bool)
        mv = np.asarray(model, dtype=np.int64)
        truth[mv[mv > 0]] = True
        action = np.zeros((n, g.n_observations), dtype=np.int64)
        nxt = np.zeros((n, g.n_observations), dtype=np.int64)
        for (z, y), bits in self.out.items():
            code = 0
            for i, b in enumerate(bits):
                if truth[b]:
                    code |= 1 << i
            action[z, y] = code
        if prep.moore:
            for z in range(n):
                action[z, :] = action[z, self.ys[0]] if self.ys else 0
        for z in range(n):
            for y in self.ys:
                nxt[z, y] = next(z2 for z2 in range(n) if truth[self.tau[z, y, z2]])
        mealy = prep._restrict(MealyMachine(n, g.n_observations, 0, action, nxt))
        stats["controller_states"] = mealy.n_states
        return BoundResult(n, "sat", mealy, stats)


# ---------------------------------------------------------------------------------------------
# Model check of a model against a game UCA (own reachability check)
# ---------------------------------------------------------------------------------------------


def check_model(game: GameUCA, mealy: MealyMachine) -> tuple[bool, str]:
    """Whether every run of ``game`` on every closed-loop word of ``mealy`` is accepted.

    Explores the reachable (automaton state, memory) pairs; fails if an undefined entry is
    reached, a bad (rejecting-sink) state is reached, or a rejecting transition lies on a cycle.
    """
    start = [(q, mealy.initial) for q in dict.fromkeys(game.initial)]
    index: dict[tuple[int, int], int] = {p: i for i, p in enumerate(start)}
    order = list(start)
    edges: list[list[tuple[int, bool]]] = []
    i = 0
    while i < len(order):
        q, z = order[i]
        i += 1
        out: list[tuple[int, bool]] = []
        for y in range(game.n_observations):
            if not game.possible(q, y):
                continue
            u = int(mealy.action[z, y])
            if u < 0:
                return False, f"controller undefined at memory {z}, observation {y} (state {q})"
            z2 = int(mealy.next_state[z, y])
            for q2, rej in game.delta(q, y, u):
                p = (q2, z2)
                j = index.get(p)
                if j is None:
                    j = len(order)
                    index[p] = j
                    order.append(p)
                out.append((j, bool(rej)))
        edges.append(out)
    adj = [sorted({j for j, _ in e}) for e in edges]
    comp = strongly_connected_components(len(order), adj)
    for a, e in enumerate(edges):
        for b, rej in e:
            if rej and comp[a] == comp[b]:
                qa, za = order[a]
                return False, f"rejecting cycle through state {qa} with memory {za}"
    return True, f"{len(order)} closed-loop pairs, no rejecting cycle"


# ---------------------------------------------------------------------------------------------
# Search over n
# ---------------------------------------------------------------------------------------------


def search(
    encoder: BoundedEncoder,
    *,
    min_states: int = 1,
    max_states: int = 8,
    timeout: float | None = None,
    max_clauses: int | None = None,
    incremental: bool = True,
    progress: bool = False,
    log: Callable[[str], None] | None = None,
) -> tuple[BoundResult | None, list[dict[str, object]], str]:
    """Try ``n = min_states..max_states``; returns (first sat result, per-n stats, stop reason)
    with stop reason ``"sat"``, ``"bound"``, ``"timeout"`` or ``"too_large"``.

    ``incremental``: one solver, one model state added per bound (the figures per ``n`` are
    then cumulative, ``solve_seconds`` per bound); else every bound is encoded afresh.
    """
    deadline = None if timeout is None else time.perf_counter() + timeout
    stats: list[dict[str, object]] = []

    def record(r: BoundResult) -> None:
        r.stats["status"] = r.status
        stats.append(r.stats)
        if progress and log is not None:
            log(f"n={r.n}: {r.status} {r.stats}")

    if not incremental or encoder.initial_bad:
        for n in range(min_states, max_states + 1):
            r = encoder.solve(n, deadline=deadline, max_clauses=max_clauses)
            record(r)
            if r.status == "sat":
                return r, stats, "sat"
            if r.status in ("timeout", "too_large"):
                return None, stats, r.status
        return None, stats, "bound"
    enc = Encoding(
        encoder, width_states=max_states, factor=encoder.factor, symmetry=encoder.symmetry
    )
    try:
        for n in range(1, max_states + 1):
            if max_clauses is not None:
                est = encoder.predicted_clauses(n, encoder.factor)
                if est > max_clauses:
                    record(BoundResult(n, "too_large", None, {"n": n, "predicted_clauses": est}))
                    return None, stats, "too_large"
            if not enc.add_state(deadline):
                record(enc.timeout_result("encoding"))
                return None, stats, "timeout"
            if n < min_states:
                continue
            r = enc.solve(deadline)
            r.stats["incremental"] = True
            record(r)
            if r.status == "sat":
                return r, stats, "sat"
            if r.status == "timeout":
                return None, stats, "timeout"
        return None, stats, "bound"
    finally:
        enc.close()


# ---------------------------------------------------------------------------------------------
# A sound unrealizability check for the ABoCD product: the full-information Buchi game
# ---------------------------------------------------------------------------------------------


def full_information_dual(prod: ProductUCA) -> bool:
    """Whether the environment wins the full-information relaxation of the product game.

    The controller sees the product state ``(x, q)`` and picks ``u``; the environment picks
    any transition of ``(x, q)`` on ``u`` (a successor state, an automaton move, an
    observation in ``H(x)``) and wins if rejecting transitions (the sink's included) are taken
    infinitely often. Playing its winning strategy here against any output-feedback controller
    (which knows less) yields a closed-loop path that blocks or violates the task, so ``True``
    proves unrealizability; ``False`` proves nothing. Solved as a Buchi game (greatest fixpoint
    of attractors, each computed with counters in linear time).
    """
    ns = prod.n_states
    sink = prod.sink
    n_in = max(prod.n_inputs, 1)
    succ: list[list[tuple[Transition, ...]]] = [prod.succ[s] for s in range(sink)]
    succ.append([((sink, True),)] * n_in)
    # predecessors: for each state s2, the (s, u) with an edge into s2
    pred: list[list[tuple[int, int]]] = [[] for _ in range(ns)]
    for s in range(ns):
        for u, ts in enumerate(succ[s]):
            for s2, _ in ts:
                pred[s2].append((s, u))
    target = np.ones(ns, dtype=bool)
    while True:
        attr = _env_attractor(succ, pred, target)
        if np.array_equal(attr, target):
            break
        target = attr & target
    return bool(any(target[s] for s in prod.initial))


def _env_attractor(succ, pred, target: np.ndarray) -> np.ndarray:
    """States from which the environment forces a rejecting transition into ``target`` after
    finitely many steps (other transitions may lead into the attractor)."""
    ns = len(succ)
    attr = np.zeros(ns, dtype=bool)
    good = [np.zeros(len(succ[s]), dtype=bool) for s in range(ns)]
    missing = np.array([len(succ[s]) for s in range(ns)], dtype=np.int64)
    stack: list[int] = []
    for s in range(ns):
        for u, ts in enumerate(succ[s]):
            if any(m and target[s2] for s2, m in ts):
                good[s][u] = True
                missing[s] -= 1
        if missing[s] == 0 and len(succ[s]):
            attr[s] = True
            stack.append(s)
    while stack:
        s2 = stack.pop()
        for s, u in pred[s2]:
            if not good[s][u]:
                good[s][u] = True
                missing[s] -= 1
                if missing[s] == 0 and not attr[s]:
                    attr[s] = True
                    stack.append(s)
    return attr


# ---------------------------------------------------------------------------------------------
# The engine entry point
# ---------------------------------------------------------------------------------------------


def solve(
    system: FiniteSystem,
    formula: str,
    *,
    timeout: float | None = None,
    progress: bool = False,
    max_states: int = 8,
    min_states: int = 1,
    max_clauses: int | None = 200_000_000,
    solver: str = DEFAULT_SOLVER,
    dual: bool = True,
    incremental: bool = True,
    factor: bool = True,
    symmetry: bool = True,
    **options: object,
) -> SynthesisResult:
    """Engine ``"sat"``: bounded synthesis of an output-feedback controller for ``system``.

    Builds the UCA of ``formula`` over the system's propositions, the product of Def. 3 and
    searches models with ``min_states..max_states`` states (``incremental``: one solver grown
    by one model state per bound). ``realizable`` is ``True`` with the controller, ``False``
    when the full-information relaxation is already lost (``dual``), else ``None``
    (``bound_reached``, a timeout, or the encoding would exceed ``max_clauses``).
    """
    if options:
        raise ValueError(f"unknown option(s) for engine 'sat': {', '.join(sorted(options))}")
    import sys

    def log(msg: str) -> None:
        print(f"[sat] {msg}", file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    uca = universal_cobuchi(formula, system.propositions)
    t_aut = time.perf_counter()
    prod = product_uca(system, uca)
    t_prod = time.perf_counter()
    report: dict[str, object] = {
        "engine": "sat",
        "automaton_states": uca.n_states,
        "product_states": prod.n_states,
        "product_transitions": prod.n_transitions,
        "automaton_seconds": round(t_aut - t0, 4),
        "product_seconds": round(t_prod - t_aut, 4),
        "solver": solver,
        "incremental": incremental,
        "factor": factor,
        "symmetry": symmetry,
        "max_states": max_states,
    }
    if progress:
        log(f"automaton {uca.n_states} states, product {prod.n_states} states "
            f"({prod.n_transitions} transitions)")
    if dual and full_information_dual(prod):
        report.update(
            realizable=False, controller_states=0, encoding=[], bound_reached=False, stop="dual",
            reason="the environment wins even against a controller that observes the state",
            seconds=round(time.perf_counter() - t0, 4),
        )
        return SynthesisResult(False, None, report)
    report["dual_seconds"] = round(time.perf_counter() - t_prod, 4)
    enc = BoundedEncoder(
        game_from_product(prod), solver=solver, factor=factor, symmetry=symmetry
    )
    report["prepared"] = enc.summary()
    if progress:
        log(f"prepared: {enc.summary()}")
    left = None if timeout is None else max(0.0, timeout - (time.perf_counter() - t0))
    res, stats, why = search(
        enc, min_states=min_states, max_states=max_states, timeout=left,
        max_clauses=max_clauses, incremental=incremental, progress=progress, log=log,
    )
    report["encoding"] = stats
    report["bound_reached"] = why == "bound"
    report["stop"] = why
    if res is None:
        report.update(realizable=None, controller_states=0,
                      seconds=round(time.perf_counter() - t0, 4))
        return SynthesisResult(None, None, report)
    ok, msg = check_model(enc.game, res.mealy)
    if not ok:  # pragma: no cover - an encoding bug
        raise RuntimeError(f"bounded synthesis produced a wrong model: {msg}")
    report.update(
        realizable=True, controller_states=res.mealy.n_states, model_states=res.n,
        self_check=msg, seconds=round(time.perf_counter() - t0, 4),
    )
    return SynthesisResult(True, res.mealy, report)
