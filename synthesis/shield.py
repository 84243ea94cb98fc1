"""A safety shield for ``G !unsafe`` under partial observation, over knowledge sets.

The partial-observation safety game on a :class:`~synthesis.finite_system.FiniteSystem`: a
*knowledge set* ``K`` is the set of abstract states consistent with the observations and inputs
so far. Input ``u`` in ``K`` leads, on observation ``o``, to ``post(K, u) & H^-1(o)``. ``K`` is
*safe* when none of its states may satisfy the unsafe proposition (``pred_may``); ``u`` is
*enabled* in ``K`` when it is enabled in every state of ``K`` (a disabled input leaves the
domain, e.g. the arena). The winning region is the greatest set ``W`` of safe knowledge sets
such that every ``K`` in ``W`` has an enabled input all of whose successors lie in ``W``.

:func:`build_shield` explores the knowledge sets reachable from the initial ones, then computes
``W`` by backward propagation of losing sets (a counter per (set, input) pair). The shield
allows ``u`` in ``K`` iff every successor of ``(K, u)`` is in ``W``. Soundness for the real robot
is the engine's (Thm. 1 of Schmuck and Zareian): the abstraction over-approximates the robot,
so the true cell always lies in the tracked knowledge set. :mod:`synthesis.shield_check`
re-checks a built shield with code that shares nothing with this module.

Box hulls (``knowledge="hull"``, or ``"auto"`` once the exact game exceeds its budget). Where
tile edges lie off the grid the exact game need not close (ABoCD-PaperTiles-v0: more than
500,000 sets). The hull game tracks supersets of the exact knowledge instead: an input is
offered only if ``post(K, u)`` lies in the full-observation winning cells (:func:`safe_cells`),
and each successor is widened to its box hull over those cells (:func:`_explore_hull`). The
true knowledge always lies in the tracked set, so the hull shield is sound and only more
conservative; the check accepts a stored superset of the recomputed successor for this reason.
An exact shield's ``stats`` keep their keys (the shield behaviour id digests them); a hull
shield's add ``representation``, ``safe_cells`` and, under ``"auto"``, ``exact_budget``.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from synthesis.finite_system import FiniteSystem

Array = np.ndarray


class ShieldError(ValueError):
    """The shield cannot be built (too many knowledge sets, or no safe start)."""


@dataclass
class Shield:
    """A safety shield as plain data.

    - ``sets[i]``: knowledge set ``i`` (sorted abstract-state ids);
    - ``allowed[i]``: bool mask over inputs, the inputs the shield allows in set ``i`` (all
      ``False`` outside the winning region);
    - ``successor[(i, u, o)]``: the set reached from ``i`` by input ``u`` and observation ``o``
      (for every allowed ``u``; observations the abstraction rules out are absent);
    - ``initial[o]``: the set after the first observation ``o`` (absent when impossible);
    - ``unsafe``: the proposition the shield keeps false;
    - ``representation``: ``"exact"`` knowledge sets or ``"hull"`` supersets of them.
    """

    n_inputs: int
    unsafe: str
    sets: list[tuple[int, ...]]
    allowed: Array
    successor: dict[tuple[int, int, int], int]
    initial: dict[int, int]
    stats: dict[str, object] = field(default_factory=dict)
    representation: str = "exact"

    def winning(self, i: int) -> bool:
        """Is knowledge set ``i`` in the winning region (some input allowed)?"""
        return bool(self.allowed[i].any())


def _post(system: FiniteSystem, cells: Array, u: int) -> Array | None:
    """The successor states of ``cells`` under ``u`` (``None``: ``u`` disabled somewhere)."""
    n_in = system.n_inputs
    pairs = cells.astype(np.int64) * n_in + u
    lo = system.succ_ptr[pairs]
    hi = system.succ_ptr[pairs + 1]
    if np.any(hi <= lo):
        return None
    parts = [system.succ_idx[a:b] for a, b in zip(lo.tolist(), hi.tolist(), strict=True)]
    return np.unique(np.concatenate(parts))


def _split(system: FiniteSystem, cells: Array) -> dict[int, tuple[int, ...]]:
    """``cells`` grouped by the observations they can produce (a cell may be in several)."""
    obs = system.observations[cells]
    return {
        int(o): tuple(int(c) for c in cells[obs[:, o]]) for o in np.flatnonzero(obs.any(axis=0))
    }


class _TooManySets(ShieldError):
    """More knowledge sets are reachable than the budget allows."""


def build_shield(
    system: FiniteSystem,
    unsafe: str = "obstacle",
    *,
    max_sets: int = 500_000,
    knowledge: str = "exact",
    exact_sets: int | None = None,
) -> Shield:
    """The safety shield for ``G !unsafe`` on ``system`` (see the module docstring).

    ``knowledge``: ``"exact"`` (exact knowledge sets), ``"hull"`` (box hulls, see
    :func:`_explore_hull`; needs a grid abstraction) or ``"auto"`` (exact with a budget of
    ``exact_sets`` sets, default ``max_sets``, then hulls). Raises :class:`ShieldError` when more
    than ``max_sets`` knowledge sets are reachable or when no initial knowledge set is winning.
    """
    if unsafe not in system.propositions:
        raise ShieldError(f"unknown proposition {unsafe!r}; known: {system.propositions}")
    if knowledge not in ("exact", "hull", "auto"):
        raise ValueError(f"knowledge must be 'exact', 'hull' or 'auto', not {knowledge!r}")
    t0 = time.perf_counter()
    bad = system.pred_may[:, system.propositions.index(unsafe)]
    if knowledge == "hull":
        return _solve(system, unsafe, *_explore_hull(system, bad, max_sets), t0)
    budget = max_sets if knowledge == "exact" or exact_sets is None else exact_sets
    try:
        game = _explore_exact(system, bad, budget)
    except _TooManySets:
        if knowledge == "exact":
            raise
        shield = _solve(system, unsafe, *_explore_hull(system, bad, max_sets), t0)
        shield.stats["exact_budget"] = budget
        return shield
    return _solve(system, unsafe, *game, t0)


_Edges = dict[int, list[dict[int, int] | None]]
"""``edges[i][u]``: successor ids of ``(i, u)`` by observation, ``None`` when ``u`` is not
offered (disabled somewhere in set ``i``, or, for hulls, leading out of the safe cells)."""
_Game = tuple[list[tuple[int, ...]], list[bool], dict[int, int], _Edges, dict[str, object]]


class _Sets:
    """The interned knowledge sets of an exploration and its work queue."""

    def __init__(self, keep: Array, max_sets: int) -> None:
        self.keep = keep  # cells a set may hold and still be expanded
        self.max_sets = max_sets
        self.index: dict[tuple[int, ...], int] = {}
        self.sets: list[tuple[int, ...]] = []
        self.safe: list[bool] = []
        self.queue: deque[int] = deque()

    def intern(self, k: tuple[int, ...]) -> int:
        i = self.index.get(k)
        if i is None:
            if len(self.sets) >= self.max_sets:
                raise _TooManySets(
                    f"more than {self.max_sets} knowledge sets are reachable; the shield is too "
                    "large"
                )
            i = self.index[k] = len(self.sets)
            self.sets.append(k)
            self.safe.append(bool(self.keep[list(k)].all()))
            self.queue.append(i)
        return i


def _explore_sets(
    system: FiniteSystem,
    store: _Sets,
    widen: Callable[[tuple[int, ...], int], tuple[int, ...]],
    leaves: Callable[[Array], bool],
) -> tuple[dict[int, int], _Edges]:
    """Every knowledge set reachable from the initial ones (each widened by ``widen(set,
    observation)``), with its successors; an input whose post ``leaves`` is not offered."""
    initial = {
        o: store.intern(widen(k, o))
        for o, k in _split(system, np.asarray(system.initial, dtype=np.int64)).items()
    }
    edges: _Edges = {}
    while store.queue:
        i = store.queue.popleft()
        if not store.safe[i]:
            continue
        cells = np.asarray(store.sets[i], dtype=np.int64)
        row: list[dict[int, int] | None] = []
        for u in range(system.n_inputs):
            post = _post(system, cells, u)
            if post is None or leaves(post):
                row.append(None)
                continue
            row.append({o: store.intern(widen(k, o)) for o, k in _split(system, post).items()})
        edges[i] = row
    return initial, edges


def _explore_exact(system: FiniteSystem, bad: Array, max_sets: int) -> _Game:
    """Every exact knowledge set reachable from the initial ones, with its successors."""
    t0 = time.perf_counter()
    store = _Sets(~bad, max_sets)
    initial, edges = _explore_sets(system, store, lambda k, o: k, lambda post: False)
    stats: dict[str, object] = {"explore_seconds": round(time.perf_counter() - t0, 3)}
    return store.sets, store.safe, initial, edges, stats


def safe_cells(system: FiniteSystem, bad: Array) -> Array:
    """The cells from which ``G !unsafe`` is won under *full* observation (bool mask).

    The greatest fixpoint ``W = {x safe : some u enabled in x with F^(x, u) <= W}``. A
    knowledge set holding a cell outside ``W`` is losing under partial observation too.
    """
    n_pairs = system.n_states * system.n_inputs
    counts = np.diff(system.succ_ptr)
    source = np.repeat(np.arange(n_pairs), counts)
    enabled = (counts > 0).reshape(system.n_states, system.n_inputs)
    win = ~np.asarray(bad, dtype=bool)
    while True:
        leaks = np.bincount(source, weights=~win[system.succ_idx], minlength=n_pairs) > 0
        ok = enabled & ~leaks.reshape(system.n_states, system.n_inputs)
        nxt = win & ok.any(axis=1)
        if np.array_equal(nxt, win):
            return win
        win = nxt


def _explore_hull(system: FiniteSystem, bad: Array, max_sets: int) -> _Game:
    """The hull knowledge sets reachable from the initial ones, with their successors.

    ``u`` is offered in ``K`` only if ``post(K, u)`` lies in :func:`safe_cells`; the successor on
    observation ``o`` is ``{x in box_g(K'), x full-observation safe, o in H^(x)}`` over the heading
    groups ``g`` (:class:`~synthesis.engines.knowledge.hull.HullGeometry`), a superset of
    ``K' = post(K, u) & H^-1(o)``. So every hull set holds the exact knowledge of every run that
    reaches it, and a shield safe on hull sets is safe (more conservative than the exact one).
    """
    from synthesis.engines.knowledge.hull import HullGeometry, hull_pairs

    t0 = time.perf_counter()
    geo = HullGeometry.of(system)
    if geo is None:
        raise ShieldError("hull knowledge needs a grid abstraction (meta['grid_cells'])")
    win = safe_cells(system, bad)
    obs = np.ascontiguousarray(system.observations, dtype=np.bool_)
    buf = np.empty(system.n_states, dtype=np.int64)
    no_within = np.zeros(0, dtype=np.bool_)

    def hull(k: tuple[int, ...], o: int) -> tuple[int, ...]:
        cells = np.asarray(k, dtype=np.int64)
        if not win[cells].all():
            return k  # losing anyway: keep it exact so it holds the true knowledge
        w = hull_pairs(
            cells, system.n_states, 1, o, geo.coords, geo.box_strides, geo.box_shape, geo.snap,
            geo.offset, geo.group, geo.n_groups, win, obs, no_within, buf,
        )  # fmt: skip
        return tuple(buf[:w].tolist())

    store = _Sets(win, max_sets)
    initial, edges = _explore_sets(system, store, hull, lambda post: not win[post].all())
    return (
        store.sets,
        store.safe,
        initial,
        edges,
        {
            "representation": "hull",
            "safe_cells": int(win.sum()),
            "explore_seconds": round(time.perf_counter() - t0, 3),
        },
    )


def _solve(
    system: FiniteSystem,
    unsafe: str,
    sets: list[tuple[int, ...]],
    safe: list[bool],
    initial: dict[int, int],
    edges: _Edges,
    extra: dict[str, object],
    t0: float,
) -> Shield:
    """The winning region of the explored game and the shield it gives."""
    # greatest fixpoint: a set loses when it is unsafe or every input has a losing successor
    n = len(sets)
    win = np.asarray(safe, dtype=bool)
    live = np.zeros((n, system.n_inputs), dtype=bool)  # (set, input) pairs still possible
    parents: dict[int, list[tuple[int, int]]] = {}
    for i, row in edges.items():
        for u, succ in enumerate(row):
            if succ is None or not all(win[j] for j in succ.values()):
                continue
            live[i, u] = True
            for j in set(succ.values()):
                parents.setdefault(j, []).append((i, u))
    n_live = live.sum(axis=1)
    dead = deque(int(i) for i in np.flatnonzero(win & (n_live == 0)))
    for i in dead:
        win[i] = False
    while dead:
        j = dead.popleft()
        for i, u in parents.get(j, ()):
            if not live[i, u]:
                continue
            live[i, u] = False
            n_live[i] -= 1
            if n_live[i] == 0 and win[i]:
                win[i] = False
                dead.append(i)
    allowed = live & win[:, None]
    successor = {
        (i, u, o): j
        for i, row in edges.items()
        for u, succ in enumerate(row)
        if allowed[i, u] and succ is not None
        for o, j in succ.items()
    }
    if not any(win[i] for i in initial.values()):
        raise ShieldError(f"no initial knowledge set is winning for G !{unsafe}")
    representation = str(extra.get("representation", "exact"))
    stats: dict[str, object] = {
        "knowledge_sets": n,
        "winning_sets": int(win.sum()),
        "max_set_size": max((len(k) for k in sets), default=0),
    }
    stats.update(extra)
    stats["seconds"] = round(time.perf_counter() - t0, 3)
    return Shield(
        n_inputs=system.n_inputs,
        unsafe=unsafe,
        sets=sets,
        allowed=allowed,
        successor=successor,
        initial=initial,
        stats=stats,
        representation=representation,
    )


class ShieldMonitor:
    """Tracks the knowledge set online and says which inputs the shield allows.

    ``reset(o)`` after the first abstract observation, ``allowed()`` the input mask,
    ``step(u, o)`` after input ``u`` produced abstract observation ``o``. An observation the
    abstraction rules out, or a disallowed input, raises :class:`ShieldError` (never expected
    with a sound abstraction and a shielded input).
    """

    def __init__(self, shield: Shield) -> None:
        self.shield = shield
        self.current = -1

    def reset(self, observation: int) -> None:
        k = self.shield.initial.get(int(observation))
        if k is None:
            raise ShieldError(f"first observation {observation} is impossible in the abstraction")
        self.current = k

    def allowed(self) -> Array:
        return self.shield.allowed[self.current].copy()

    def step(self, action: int, observation: int) -> None:
        key = (self.current, int(action), int(observation))
        nxt = self.shield.successor.get(key)
        if nxt is None:
            if not self.shield.allowed[self.current, int(action)]:
                raise ShieldError(f"input {action} is not allowed by the shield here")
            raise ShieldError(
                f"observation {observation} after input {action} is impossible in the "
                "abstraction: it does not cover this run"
            )
        self.current = nxt
