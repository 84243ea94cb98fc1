"""An independent certificate for a synthesized output-feedback controller.

:func:`certify` checks a Mealy controller against a finite system and an LTL formula without
using any part of the synthesis engines or of :mod:`synthesis.automata`: it builds the closed
loop of the system and the controller explicitly (over every observation the system may emit
and every successor it may take), checks that no reachable closed-loop state is blocked, and
then asks Spot's own product and emptiness check whether some run of the closed loop produces a
word of the negated formula. Only :mod:`spot` (with its BDD module) and :mod:`numpy` are used.

Word semantics: the letter of step ``k`` is a valuation of ``x_k``, the system's state when the
controller reads the observation ``y_k`` (``y_k in H(x_k)``), applies ``u_k = action[z_k, y_k]``
and moves to ``z_{k+1} = next_state[z_k, y_k]``; the system moves to some ``x_{k+1}`` in
``F(x_k, u_k)``. A state may produce every valuation between its ``must`` and ``may`` sets.

The controller is checked in the form it is given: a dense :class:`MealyMachine` by indexing
its tables, a compact stored form (a sparse table or decision trees, as a controller file
holds it) through its own vectorised ``lookup(z, y)``, so that the certificate speaks about
exactly the object that is stored and run, not about a table converted back from it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import spot
from spot import buddy

from synthesis.controller.mealy import MealyMachine
from synthesis.finite_system import FiniteSystem

__all__ = ["Certificate", "Controller", "certify"]

EDGE_CHUNK = 1 << 16
"""Closed-loop edges handed to Spot per batch of Python integers."""


class Controller(Protocol):
    """A compact controller: sizes, initial memory state and a vectorised lookup returning
    ``(action, next_state)`` arrays, ``-1`` where it is undefined."""

    n_states: int
    n_observations: int
    initial: int

    def lookup(self, z: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


def _lookup(
    controller: MealyMachine | Controller, z: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(controller, MealyMachine):
        return controller.action[z, y], controller.next_state[z, y]
    u, z2 = controller.lookup(z, y)
    return np.asarray(u, dtype=np.int64).reshape(-1), np.asarray(z2, dtype=np.int64).reshape(-1)


MAX_LISTED_BLOCKED = 50
"""At most this many blocked closed-loop entries are listed (``blocked_total`` counts all)."""


@dataclass
class Certificate:
    """The verdict of :func:`certify`.

    ``ok`` holds iff the controller is feedback-composable with the system (no reachable
    closed-loop state is blocked) and no closed-loop run violates the formula. ``blocked``
    lists (up to :data:`MAX_LISTED_BLOCKED`) reachable ``(x, z, y)`` at which the controller is
    undefined or picks an input that is not enabled (or does not exist). ``counterexample``,
    when the formula can be violated, holds a lasso run of the closed loop (``prefix`` and
    ``cycle`` of steps ``{x, z, y, u, letter}``) and its word as Spot prints it.
    """

    ok: bool
    reason: str
    closed_loop_states: int = 0
    closed_loop_edges: int = 0
    blocked: list[dict[str, object]] = field(default_factory=list)
    blocked_total: int = 0
    counterexample: dict[str, object] | None = None
    seconds: float = 0.0

    def summary(self) -> dict[str, object]:
        """A JSON-serialisable dict of the verdict (for reports)."""
        return {
            "ok": self.ok,
            "reason": self.reason,
            "closed_loop_states": self.closed_loop_states,
            "closed_loop_edges": self.closed_loop_edges,
            "blocked_total": self.blocked_total,
            "blocked": self.blocked,
            "counterexample": self.counterexample,
            "seconds": round(self.seconds, 4),
        }


def _formula_propositions(f: spot.formula) -> list[str]:
    # an explicit stack: Spot's ``traverse`` recurses once per nesting level in Python, and a
    # formula 1,000 operators deep would end in a RecursionError instead of a check
    names: set[str] = set()
    seen: set[int] = set()
    stack = [f]
    while stack:
        g = stack.pop()
        if g.id() in seen:
            continue
        seen.add(g.id())
        if g.kind() == spot.op_ap:
            names.add(g.ap_name())
        stack.extend(g)
    return sorted(names)


def _parse(formula: str | spot.formula) -> spot.formula:
    if isinstance(formula, spot.formula):
        return spot.formula(str(formula))
    try:
        return spot.formula(formula)
    except SyntaxError as exc:
        raise ValueError(f"cannot parse formula {formula!r}: {str(exc).strip()}") from None


class _SeenPairs:
    """A set of pair codes as a few sorted runs (each at most half the size of the one before):
    memory grows with the pairs reached, not with ``|X| * |Z|`` (a bitmap over every pair of a
    65,536-cell floor and an 87,703-state controller is 5.7 GB), and adding a layer of the
    search costs ``O(log n)`` look-ups per code."""

    def __init__(self, codes: np.ndarray) -> None:
        self.runs: list[np.ndarray] = [np.unique(codes)]

    def add_new(self, codes: np.ndarray) -> np.ndarray:
        """Add ``codes``; return those not seen before (sorted, unique)."""
        new = np.unique(codes)
        for run in self.runs:
            if len(new) == 0:
                break
            at = np.minimum(np.searchsorted(run, new), len(run) - 1)
            new = new[run[at] != new]
        if len(new):
            self.runs.append(new)
            while len(self.runs) > 1 and len(self.runs[-2]) <= 2 * len(self.runs[-1]):
                last = self.runs.pop()
                merged = np.concatenate([self.runs.pop(), last])
                merged.sort(kind="stable")  # two sorted runs: a linear merge
                self.runs.append(merged)
        return new


def _explore(
    system: FiniteSystem, mealy: MealyMachine | Controller
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, object]], int]:
    """Breadth-first closed loop over pairs ``x * Z + z`` reachable from ``X0 x {z0}``.

    Returns the reachable pair codes (in discovery order), the distinct edges ``(src, dst)`` as
    pair codes, the blocked list and the number of blocked entries.
    """
    n_z = mealy.n_states
    n_u = system.n_inputs
    obs = np.asarray(system.observations, dtype=bool)
    ptr = np.asarray(system.succ_ptr, dtype=np.int64)
    idx = np.asarray(system.succ_idx, dtype=np.int64)

    start = np.unique(np.asarray(system.initial, dtype=np.int64)) * n_z + mealy.initial
    seen = _SeenPairs(start)
    order = [start]
    frontier = start
    e_src: list[np.ndarray] = []
    e_dst: list[np.ndarray] = []
    blocked: list[dict[str, object]] = []
    blocked_total = 0
    while frontier.size:
        xs, zs = np.divmod(frontier, n_z)
        # every (pair, y) with y in H(x)
        rows, ys = np.nonzero(obs[xs])
        src = frontier[rows]
        x = xs[rows]
        z = zs[rows]
        u, z2 = _lookup(mealy, z, ys)
        undefined = u < 0
        bad_memory = ~undefined & ((z2 < 0) | (z2 >= n_z))
        bad_input = ~undefined & ~bad_memory & (u >= n_u)
        safe_u = np.where(undefined | bad_input | bad_memory, 0, u)
        pair = x * n_u + safe_u
        count = ptr[pair + 1] - ptr[pair]
        disabled = ~undefined & ~bad_input & ~bad_memory & (count == 0)
        bad = undefined | bad_input | bad_memory | disabled
        if bad.any():
            blocked_total += int(bad.sum())
            for k in np.flatnonzero(bad)[: max(0, MAX_LISTED_BLOCKED - len(blocked))]:
                if undefined[k]:
                    why = "controller undefined at this observation"
                elif bad_memory[k]:
                    why = f"next memory state {int(z2[k])} does not exist ({n_z} states)"
                elif bad_input[k]:
                    why = f"input {int(u[k])} does not exist (system has {n_u} inputs)"
                else:
                    why = f"input {int(u[k])} is not enabled in state {int(x[k])}"
                blocked.append(
                    {
                        "x": int(x[k]),
                        "z": int(z[k]),
                        "y": int(ys[k]),
                        "u": int(u[k]),
                        "reason": why,
                    }
                )
        good = ~bad
        src, z2, pair, count = src[good], z2[good], pair[good], count[good]
        # expand CSR ranges: one row per successor x'
        total = int(count.sum())
        rep = np.repeat(np.arange(len(pair)), count)
        offs = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
        succ = idx[ptr[pair][rep] + offs]
        dst = succ * n_z + z2[rep]
        # one edge per (src, dst): every src is in this layer only
        src_r = src[rep]
        o = np.lexsort((dst, src_r))
        src_r, dst = src_r[o], dst[o]
        keep = np.ones(len(o), dtype=bool)
        keep[1:] = (src_r[1:] != src_r[:-1]) | (dst[1:] != dst[:-1])
        e_src.append(src_r[keep])
        e_dst.append(dst[keep])
        new = seen.add_new(dst)
        order.append(new)
        frontier = new
    states = np.concatenate(order)

    def cat(parts: list[np.ndarray]) -> np.ndarray:
        return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)

    return states, cat(e_src), cat(e_dst), blocked, blocked_total


def certify(
    system: FiniteSystem,
    mealy: MealyMachine | Controller,
    formula: str | spot.formula,
) -> Certificate:
    """Check that ``mealy`` controls ``system`` so that every closed-loop run satisfies ``formula``.

    ``mealy`` is a dense :class:`MealyMachine` or a compact :class:`Controller` (evaluated
    through its own ``lookup``).

    Returns a :class:`Certificate`; ``ValueError`` only for a formula that does not parse or
    names a proposition the system does not interpret.
    """
    t0 = time.perf_counter()
    f = _parse(formula)
    aps = _formula_propositions(f)
    unknown = [p for p in aps if p not in system.propositions]
    if unknown:
        raise ValueError(
            f"formula {str(formula)!r} uses proposition(s) {', '.join(unknown)} that the system "
            f"does not interpret (system propositions: {', '.join(system.propositions) or '-'})"
        )
    if mealy.n_observations != system.n_observations:
        return Certificate(
            ok=False,
            reason=(
                f"controller reads {mealy.n_observations} observations but the system has "
                f"{system.n_observations}"
            ),
            seconds=time.perf_counter() - t0,
        )

    loop = _closed_loop_product(system, mealy, f, aps)
    n_states, n_edges = loop.n_states, loop.n_edges

    if loop.blocked_total:
        first = loop.blocked[0]
        reason = (
            f"{loop.blocked_total} reachable closed-loop "
            f"{'entry is' if loop.blocked_total == 1 else 'entries are'} blocked; first: "
            f"state x={first['x']}, memory z={first['z']}, observation y={first['y']}: "
            f"{first['reason']}"
        )
        cert = Certificate(
            ok=False,
            reason=reason,
            closed_loop_states=n_states,
            closed_loop_edges=n_edges,
            blocked=loop.blocked,
            blocked_total=loop.blocked_total,
        )
        # still look for a violation among the unblocked runs (useful diagnostics)
        cex = _violation(loop, system, mealy)
        if cex is not None:
            cert.counterexample = cex
            cert.reason += "; and a run violates the formula"
        cert.seconds = time.perf_counter() - t0
        return cert

    cex = _violation(loop, system, mealy)
    if cex is not None:
        return Certificate(
            ok=False,
            reason=f"a closed-loop run violates the formula: {cex['word']}",
            closed_loop_states=n_states,
            closed_loop_edges=n_edges,
            counterexample=cex,
            seconds=time.perf_counter() - t0,
        )
    return Certificate(
        ok=True,
        reason=(
            f"certified: {n_states} reachable closed-loop states, none blocked, "
            "no run violates the formula"
        ),
        closed_loop_states=n_states,
        closed_loop_edges=n_edges,
        seconds=time.perf_counter() - t0,
    )


@dataclass
class _LoopProduct:
    """Spot's product of the closed loop with the negated formula, and what names its states:
    Spot state ``s`` of the closed loop is the pair code ``states[s - offset]`` (state 0 is a
    fresh initial state when there are several initial pairs, ``offset`` is then 1)."""

    prod: spot.twa_graph
    bdict: spot.bdd_dict
    states: np.ndarray
    init_codes: np.ndarray
    offset: int
    labels: list[object]
    key_index: np.ndarray
    n_states: int
    n_edges: int
    blocked: list[dict[str, object]]
    blocked_total: int

    def step(
        self, system: FiniteSystem, mealy: MealyMachine | Controller, s: int, d: int, letter: object
    ) -> tuple[int, int, int, int]:
        """A closed-loop step ``(x, z, y, u)`` from Spot state ``s`` to ``d`` whose label meets
        ``letter``, found again from the system and the controller (no table of witnesses is
        kept: the closed loop of a 65,536-cell floor has millions of edges)."""
        n_z = mealy.n_states
        x2, z2_want = divmod(int(self.states[d - self.offset]), n_z)
        sources = self.init_codes if (self.offset and s == 0) else [self.states[s - self.offset]]
        for code in np.asarray(sources, dtype=np.int64).tolist():
            x, z = divmod(code, n_z)
            if (self.labels[int(self.key_index[x])] & letter) == buddy.bddfalse:
                continue
            ys = np.flatnonzero(system.observations[x])
            us, z2s = _lookup(mealy, np.full(len(ys), z, dtype=np.int64), ys)
            for y, u, z2 in zip(ys.tolist(), us.tolist(), z2s.tolist(), strict=True):
                if 0 <= u < system.n_inputs and z2 == z2_want and x2 in system.successors(x, u):
                    return x, z, y, u
        return -1, -1, -1, -1


def _closed_loop_product(
    system: FiniteSystem, mealy: MealyMachine | Controller, f: spot.formula, aps: list[str]
) -> _LoopProduct:
    """Explore the closed loop, write it as a Spot automaton (all infinite runs accepted) and
    take Spot's product with a deterministic automaton of the negated formula. The closed-loop
    automaton and the edge arrays are freed on return, so that only the product is held while
    Spot checks it for emptiness."""
    states, src, dst, blocked, blocked_total = _explore(system, mealy)
    n_z = mealy.n_states
    bdict = spot.make_bdd_dict()
    aut = spot.make_twa_graph(bdict)
    ap_var = {p: buddy.bdd_ithvar(aut.register_ap(p)) for p in aps}
    col = {p: system.propositions.index(p) for p in aps}
    aut.set_acceptance(0, spot.acc_code.t())
    aut.prop_state_acc(True)

    n_states = len(states)
    order = np.argsort(states, kind="stable")
    sorted_codes = states[order]

    def state_of(codes: np.ndarray) -> np.ndarray:
        return order[np.searchsorted(sorted_codes, codes)]

    init_codes = np.unique(np.asarray(system.initial, dtype=np.int64)) * n_z + mealy.initial
    multi_init = len(init_codes) > 1
    offset = 1 if multi_init else 0
    aut.new_states(n_states + offset)

    # label of a step from x: the valuations x may produce, over the formula's propositions
    # (bit 2i: must, bit 2i+1: may of proposition aps[i])
    key = np.zeros(system.n_states, dtype=np.int64)
    for i, p in enumerate(aps):
        key |= system.pred_must[:, col[p]].astype(np.int64) << (2 * i)
        key |= system.pred_may[:, col[p]].astype(np.int64) << (2 * i + 1)
    keys, key_index = np.unique(key, return_inverse=True)
    labels: list[object] = []
    for k in keys.tolist():
        lab = buddy.bddtrue
        for i, p in enumerate(aps):
            if k >> (2 * i) & 1:
                lab = lab & ap_var[p]
            elif not k >> (2 * i + 1) & 1:
                lab = lab & -ap_var[p]
        labels.append(lab)

    # int32 columns: a 65,536-cell floor's closed loop has millions of edges
    w_lab = key_index[src // n_z].astype(np.int32)
    w_src = (state_of(src) + offset).astype(np.int32)
    w_dst = (state_of(dst) + offset).astype(np.int32)
    n_edges = len(src)
    if multi_init:
        # a fresh initial state 0 copies the first step of every initial pair
        first = np.isin(src, init_codes)
        w_src = np.concatenate([w_src, np.zeros(int(first.sum()), dtype=w_src.dtype)])
        w_dst = np.concatenate([w_dst, w_dst[first]])
        w_lab = np.concatenate([w_lab, w_lab[first]])
    del src, dst
    new_edge = aut.new_edge
    for a in range(0, len(w_src), EDGE_CHUNK):  # in chunks: Python ints cost 36 bytes each
        b = a + EDGE_CHUNK
        for s_, d_, l_ in zip(
            w_src[a:b].tolist(), w_dst[a:b].tolist(), w_lab[a:b].tolist(), strict=True
        ):
            new_edge(s_, d_, labels[l_])
    del w_src, w_dst, w_lab
    aut.set_init_state(0 if multi_init else int(state_of(init_codes)[0]))
    # deterministic, with generic acceptance: for the alternation task 2 states against the
    # 4 of the default Buchi automaton, and a product no larger than the closed loop
    neg = spot.translate(spot.formula.Not(f), "deterministic", "generic", dict=bdict)
    prod = spot.product(aut, neg)
    return _LoopProduct(
        prod,
        bdict,
        states,
        init_codes,
        offset,
        labels,
        key_index,
        n_states,
        n_edges,
        blocked,
        blocked_total,
    )


def _violation(
    loop: _LoopProduct, system: FiniteSystem, mealy: MealyMachine | Controller
) -> dict[str, object] | None:
    """Spot's emptiness check of the product; a lasso of the closed loop if it is not empty."""
    prod = loop.prod
    if prod.is_empty():
        return None
    run = prod.accepting_run()
    pairs = prod.get_product_states()

    def left(st: object) -> int:
        return int(pairs[prod.state_number(st)][0])

    def steps(part: object, following: int) -> list[dict[str, object]]:
        # copy each label while its step proxy is alive (``label`` is a reference into it)
        seq: list[int] = []
        labels: list[object] = []
        for st in part:
            seq.append(left(st.s))
            labels.append(st.label & buddy.bddtrue)
        out: list[dict[str, object]] = []
        for i, s in enumerate(seq):
            d = seq[i + 1] if i + 1 < len(seq) else following
            x, z, y, u = loop.step(system, mealy, s, d, labels[i])
            letter = spot.bdd_format_formula(loop.bdict, labels[i])
            out.append({"x": x, "z": z, "y": y, "u": u, "letter": letter})
        return out

    first_cycle = left(run.cycle[0].s)
    prefix = steps(run.prefix, first_cycle) if len(run.prefix) else []
    cycle = steps(run.cycle, first_cycle)
    return {"word": str(spot.twa_word(run)), "prefix": prefix, "cycle": cycle}
