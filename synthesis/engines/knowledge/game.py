"""The knowledge game: positions ``(K, O)``, their expansion, solving and strategy extraction.

Semantics and the soundness of its shortcuts: :mod:`synthesis.engines.knowledge`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from synthesis.controller.mealy import MealyMachine
from synthesis.engines.games.buchi import solve_buchi_game
from synthesis.engines.knowledge.expand import successor_batch, successor_keys
from synthesis.engines.knowledge.hull import HullGeometry
from synthesis.engines.knowledge.product import KnowledgeProduct
from synthesis.engines.knowledge.store import PositionStore

INF = np.int64(1) << 60


@njit(cache=True)
def _reach(n_pos, pos_ptr, pos_env, env_ptr, env_succ, win, choice):
    """Positions reachable from the root (BFS order): through ``choice[p]`` when ``choice`` is
    given (the root's node is 0), else through every environment node of ``p`` whose
    successors all lie in ``win`` (the optimistic winning region)."""
    seen = np.zeros(n_pos, np.bool_)
    order = np.empty(n_pos, np.int64)
    order[0] = 0
    seen[0] = True
    n = 1
    i = 0
    follow = len(choice) > 0
    one = np.zeros(1, np.int64)
    while i < n:
        p = order[i]
        i += 1
        if follow:
            one[0] = choice[p] if p else 0
            nodes = one
        else:
            nodes = pos_env[pos_ptr[p] : pos_ptr[p + 1]]
        for e in nodes:
            if e < 0:
                continue
            ok = True
            if not follow:
                for k in range(env_ptr[e], env_ptr[e + 1]):
                    if not win[env_succ[k]]:
                        ok = False
                        break
            if not ok:
                continue
            for k in range(env_ptr[e], env_ptr[e + 1]):
                s = env_succ[k]
                if not seen[s]:
                    seen[s] = True
                    order[n] = s
                    n += 1
    return order[:n]


@njit(cache=True)
def _greedy_children(first, count, env_ptr, env_succ, dead, expanded, size):
    """Unexpanded successors of the environment node of a position whose successors have the
    smallest largest knowledge (then the fewest unexpanded ones); none lead to a dead one."""
    best = -1
    best_a = np.int64(1) << 60
    best_b = np.int64(1) << 60
    for e in range(first, first + count):
        ok = True
        a = np.int64(0)
        b = np.int64(0)
        for k in range(env_ptr[e], env_ptr[e + 1]):
            s = env_succ[k]
            if dead[s]:
                ok = False
                break
            a = max(a, size[s])
            if not expanded[s]:
                b += 1
        if ok and (a < best_a or (a == best_a and b < best_b)):
            best, best_a, best_b = e, a, b
    if best < 0:
        return np.zeros(0, np.int64)
    out = np.empty(env_ptr[best + 1] - env_ptr[best], np.int64)
    n = 0
    for k in range(env_ptr[best], env_ptr[best + 1]):
        s = env_succ[k]
        if not expanded[s] and not dead[s]:
            out[n] = s
            n += 1
    return out[:n]


@njit(cache=True)
def _greedy_children_of(ps, first, count, env_ptr, env_succ, dead, expanded, size):
    """:func:`_greedy_children` of each expanded position of ``ps``, concatenated in order."""
    parts = []
    n = 0
    for p in ps:
        if expanded[p]:
            c = _greedy_children(first[p], count[p], env_ptr, env_succ, dead, expanded, size)
            parts.append(c)
            n += len(c)
    out = np.empty(n, np.int64)
    k = 0
    for c in parts:
        out[k : k + len(c)] = c
        k += len(c)
    return out


@njit(cache=True)
def _key_stats(arena, start, lo, hi, distance):
    """|K|, accepting (``O`` empty) and the distance bound of the positions ``lo .. hi - 1``."""
    m = hi - lo
    size = np.empty(m, np.int64)
    acc = np.empty(m, np.int64)
    togo = np.empty(m, np.int64)
    for i in range(m):
        a, b = start[lo + i], start[lo + i + 1]
        nk = arena[a]
        size[i] = nk
        acc[i] = 1 if b == a + 1 + nk else 0
        s, t = (a + 1 + nk, b) if b > a + 1 + nk else (a + 1, a + 1 + nk)
        d = np.int64(0)
        for j in range(s, t):
            d = max(d, distance[arena[j]])
        togo[i] = d
    return size, acc, togo


class _Grow:
    """A growable int64 array."""

    def __init__(self, cap: int = 1024) -> None:
        self.a = np.empty(cap, np.int64)
        self.n = 0

    def _fit(self, n: int) -> None:
        if n > len(self.a):
            new = np.empty(max(2 * len(self.a), n), np.int64)
            new[: self.n] = self.a[: self.n]
            self.a = new

    def extend(self, values: Sequence[int] | np.ndarray) -> None:
        k = len(values)
        self._fit(self.n + k)
        self.a[self.n : self.n + k] = values
        self.n += k

    def append(self, v: int) -> None:
        self._fit(self.n + 1)
        self.a[self.n] = v
        self.n += 1

    def view(self) -> np.ndarray:
        return self.a[: self.n]


_FIELDS = ("expanded", "dead", "first", "count", "acc", "size", "rec", "togo")


class KnowledgeGame:
    """The explored part of the knowledge-breakpoint game of a system and a DBA.

    Position 0 is a virtual root whose single environment node leads to the initial positions
    (one per first observation). Every other position is a knowledge ``K`` with its breakpoint
    set ``O`` (sorted pairs ``cell * |D| + q``), interned in a :class:`PositionStore`.
    ``initial`` replaces the system's initial cells (a subset: its loss is the system's loss).
    Environment node ``e`` is input ``env_input[e]``; its successors (one per observation that
    some successor cell may emit) are ``env_succ[env_ptr[e]:env_ptr[e + 1]]`` with observations
    ``env_obs[...]``; the nodes of position ``p`` are ``first[p] .. first[p] + count[p] - 1``.
    """

    def __init__(
        self,
        product: KnowledgeProduct,
        *,
        frontier_weight: int = 64,
        hull: HullGeometry | None = None,
        heuristic: str = "size",
        initial: np.ndarray | None = None,
    ) -> None:
        if heuristic not in ("size", "distance"):
            raise ValueError(f"unknown frontier heuristic {heuristic!r} (size, distance)")
        self.pr = product
        self.hull = hull
        self.heuristic = heuristic
        self.frontier_weight = frontier_weight
        self.store = PositionStore()
        self._f = {k: _Grow() for k in _FIELDS}
        for k, v in zip(_FIELDS, (1, 0, 0, 1, 0, 0, 1, 0), strict=True):
            self._f[k].append(v)
        self.env_input = _Grow()
        self.env_ptr = _Grow()
        self.env_ptr.append(0)
        self.env_succ = _Grow()
        self.env_obs = _Grow()
        n_pairs = product.n * product.nq
        self._marks = tuple(np.zeros(n_pairs, bool) for _ in range(3))
        self._hmark = np.zeros(n_pairs, bool)
        self._ymark = np.zeros(product.obs.shape[1], bool)
        self._hbuf = np.empty(n_pairs, np.int64)
        self._obuf = np.empty(n_pairs, np.int64)
        if hull is not None:
            self._geo = (
                hull.coords,
                hull.box_strides,
                hull.box_shape,
                hull.snap,
                hull.offset,
                hull.group,
                hull.n_groups,
            )
        else:
            z = np.zeros((product.n, 1), np.int64)
            one = np.ones(1, np.int64)
            self._geo = (z, one, one, 1, z[:, 0], z[:, 0], 1)
        # the arguments after (K, O, inputs) of successor_keys, and after (positions, arena,
        # start, losing, safe) of successor_batch: the product, scratch marks and hull geometry
        pr = product
        self._kernel_tail = (
            pr.n_in,
            pr.nq,
            pr.ptr,
            pr.codes,
            pr.obs,
            pr.obs_ptr,
            pr.obs_idx,
            self._ymark,
            *self._marks,
            hull is not None,
            *self._geo,
            pr.win_pair,
            self._hmark,
            self._hbuf,
            self._obuf,
        )
        self.losing_by_min: dict[int, list[frozenset[int]]] = {}
        self._losing_min = np.zeros(n_pairs, bool)
        self.n_losing = 0
        self.max_knowledge = 0
        self._last_win = np.ones(0, bool)
        # root
        sysm = product.system
        nq, q0s = product.nq, np.asarray(product.dba.initial, np.int64)
        init = np.unique(np.asarray(sysm.initial if initial is None else initial, np.int64))
        keys, obs = [], []
        for y in range(sysm.n_observations):
            cells = init[product.obs[init, y]]
            if len(cells) == 0:
                continue
            k_arr = np.sort((cells[:, None] * nq + q0s[None, :]).ravel())
            keys.append(np.concatenate(([len(k_arr)], k_arr, k_arr)))
            obs.append(y)
        rec_start = np.concatenate(([0], np.cumsum([len(k) for k in keys])))
        ids = self._intern(np.concatenate(keys).astype(np.int32), rec_start)
        self.env_input.append(-1)
        self.env_succ.extend(ids)
        self.env_obs.extend(obs)
        self.env_ptr.append(self.env_succ.n)

    # -- positions ----------------------------------------------------------------------------

    @property
    def n_positions(self) -> int:
        return self.store.n

    def field(self, name: str) -> np.ndarray:
        """Per-position array ``name`` (one of expanded, dead, first, count, acc, size, ...)."""
        return self._f[name].view()

    def knowledge(self, p: int) -> np.ndarray:
        return self.store.knowledge(p)

    def is_open(self, p: int) -> bool:
        """Neither expanded nor dead."""
        return not (self._f["expanded"].a[p] or self._f["dead"].a[p])

    def _intern(self, data: np.ndarray, rec_start: np.ndarray) -> np.ndarray:
        lo = self.store.n
        ids = self.store.intern(data, rec_start)
        hi = self.store.n
        if hi > lo:
            size, acc, togo = _key_stats(
                self.store.arena, self.store.start, lo, hi, self.pr.distance
            )
            zeros = np.zeros(hi - lo, np.int64)
            for k, v in (
                ("expanded", zeros),
                ("dead", zeros),
                ("first", zeros),
                ("count", zeros),
                ("acc", acc),
                ("size", size),
                ("rec", zeros),
                ("togo", togo),
            ):
                self._f[k].extend(v)
            self.max_knowledge = max(self.max_knowledge, int(size.max()))
        return ids

    def subsumed(self, k_arr: np.ndarray) -> bool:
        """Does ``K`` contain a knowledge proved losing (or a pair losing with full view)?"""
        if not self.pr.win_pair[k_arr].all():
            return True
        if not self._losing_min[k_arr].any():
            return False
        ks = None
        for e in k_arr[self._losing_min[k_arr]].tolist():
            if ks is None:
                ks = frozenset(k_arr.tolist())
            for c in self.losing_by_min[e]:
                if c <= ks:
                    return True
        return False

    def add_losing(self, k_arr: np.ndarray) -> None:
        if self.subsumed(k_arr):
            return
        s = frozenset(k_arr.tolist())
        self.losing_by_min.setdefault(min(s), []).append(s)
        self._losing_min[min(s)] = True
        self.n_losing += 1

    def expand(self, p: int) -> None:
        """Create the environment nodes of position ``p`` (or mark it dead)."""
        if not self.is_open(p):
            return
        f = self._f
        k_arr = self.store.knowledge(p).astype(np.int64)
        if self.subsumed(k_arr):
            f["dead"].a[p] = 1
            return
        f["expanded"].a[p] = 1
        pr = self.pr
        allowed = np.flatnonzero(pr.safe[k_arr].all(axis=0))
        f["first"].a[p] = self.env_input.n
        f["count"].a[p] = len(allowed)
        if len(allowed) == 0:
            return
        rec_u, rec_y, rec_start, data = successor_keys(
            k_arr,
            self.store.breakpoint(p).astype(np.int64),
            allowed.astype(np.int64),
            *self._kernel_tail,
        )
        ids = self._intern(data, rec_start)
        ends = np.searchsorted(rec_u, allowed, side="right")
        self.env_input.extend(allowed)
        self.env_ptr.extend(self.env_succ.n + ends)
        self.env_succ.extend(ids)
        self.env_obs.extend(rec_y)

    def expand_many(self, ps: Sequence[int]) -> None:
        """:meth:`expand` for every position of ``ps`` (open ones, each once), in one compiled
        call and one interning of all their successors: the same game as expanding them one by
        one in this order."""
        exp, dead = self._f["expanded"].a, self._f["dead"].a
        todo = np.asarray(list(dict.fromkeys(p for p in ps if not (exp[p] or dead[p]))), np.int64)
        if len(todo) == 0:
            return
        status, n_allowed, allowed, rec_node, rec_y, rec_start, data = successor_batch(
            todo,
            self.store.arena,
            self.store.start,
            self._losing_min,
            self.pr.safe,
            self._kernel_tail,
        )
        node_start = np.concatenate(([0], np.cumsum(n_allowed)))
        rec_at = np.searchsorted(rec_node, node_start, side="left")  # a position's 1st record
        # positions left to the antichain check are expanded one by one in their place, so
        # that every position gets the id it gets when expanded alone in this order
        cuts = np.flatnonzero(status == 2).tolist()
        lo = 0
        for hi in [*cuts, len(todo)]:
            if hi > lo:
                r0, r1 = int(rec_at[lo]), int(rec_at[hi])
                n0, n1 = int(node_start[lo]), int(node_start[hi])
                self._attach(
                    todo[lo:hi],
                    status[lo:hi],
                    n_allowed[lo:hi],
                    allowed[n0:n1],
                    rec_node[r0:r1] - n0,
                    rec_y[r0:r1],
                    rec_start[r0 : r1 + 1],
                    data,
                )
            if hi < len(todo):
                self.expand(int(todo[hi]))  # the antichain check, then the expansion
            lo = hi + 1

    def _attach(
        self,
        todo: np.ndarray,
        status: np.ndarray,
        n_allowed: np.ndarray,
        allowed: np.ndarray,
        rec_node: np.ndarray,
        rec_y: np.ndarray,
        rec_start: np.ndarray,
        data: np.ndarray,
    ) -> None:
        """Intern the successors of a run of batch-expanded positions and add their nodes."""
        f = self._f
        ids = self._intern(data, rec_start)
        ok = status == 0
        done = todo[ok]
        f["expanded"].a[done] = 1
        f["dead"].a[todo[status == 1]] = 1
        counts = n_allowed[ok]
        f["first"].a[done] = self.env_input.n + np.concatenate(([0], np.cumsum(counts)[:-1]))
        f["count"].a[done] = counts
        ends = np.searchsorted(rec_node, np.arange(len(allowed)), side="right")
        self.env_input.extend(allowed)
        self.env_ptr.extend(self.env_succ.n + ends)
        self.env_succ.extend(ids)
        self.env_obs.extend(rec_y)

    # -- solving ------------------------------------------------------------------------------

    def arrays(self):
        f = self._f
        first = f["first"].view()
        expanded = f["expanded"].view().astype(bool)
        count = np.where(expanded, f["count"].view(), 0)
        pos_ptr = np.concatenate(([0], np.cumsum(count)))
        total = int(pos_ptr[-1])
        pos_env = np.repeat(first - pos_ptr[:-1], count) + np.arange(total)
        acc = f["acc"].view().astype(bool)
        acc[0] = False
        dead = f["dead"].view().astype(bool)
        frontier = ~expanded & ~dead
        return pos_ptr, pos_env, acc, dead, frontier

    def record_losing(self, win: np.ndarray, frontier: np.ndarray) -> None:
        """Add the knowledges of newly proved losing positions to the antichain."""
        rec = self._f["rec"].view()
        dead = self._f["dead"].view().astype(bool)
        new = np.flatnonzero(~win & ~frontier & ~dead & (rec == 0))
        rec[new] = 1
        for p in new.tolist():
            self.add_losing(self.store.knowledge(p).astype(np.int64))

    def good_frontier(self, win: np.ndarray) -> np.ndarray:
        """Frontier positions reachable from the root inside the optimistic winning region."""
        pos_ptr, pos_env, _, _, frontier = self.arrays()
        order = _reach(
            len(frontier),
            pos_ptr,
            pos_env,
            self.env_ptr.view(),
            self.env_succ.view(),
            win,
            np.zeros(0, np.int64),
        )
        return order[frontier[order]]

    def solve(self, optimistic: bool):
        pos_ptr, pos_env, acc, dead, frontier = self.arrays()
        n = len(acc)
        size = self._f["size"].view()
        if optimistic:
            if self.heuristic == "distance":
                # admissible: a run needs at least its full-observation distance to accept;
                # ties broken towards small knowledge
                fcost = self._f["togo"].view() + size // self.frontier_weight
            else:
                fcost = self.frontier_weight * size
            fw, fl = frontier, dead
            # warm start: expansion only takes options away from the controller (a frontier
            # position stops counting as won, or dies), so the last optimistic region contains
            # this one
            above = np.ones(n, bool)
            above[: len(self._last_win)] = self._last_win
        else:
            fcost = np.zeros(n, np.int64)
            fw, fl = np.zeros(n, bool), dead | frontier
            above = None
        win, choice, cost = solve_buchi_game(
            pos_ptr,
            pos_env,
            self.env_ptr.view(),
            self.env_succ.view(),
            acc,
            fw,
            fl,
            fcost,
            above=above,
        )
        if optimistic:
            self._last_win = win
        return win, choice, cost, frontier

    def strategy_reach(self, choice: np.ndarray) -> np.ndarray:
        """Positions reachable from the root under ``choice`` (BFS order)."""
        none = np.zeros(0, np.int64)
        return _reach(
            self.n_positions,
            none,
            none,
            self.env_ptr.view(),
            self.env_succ.view(),
            np.zeros(0, np.bool_),
            np.asarray(choice, np.int64),
        )

    def greedy_children_of(self, ps: Sequence[int]) -> np.ndarray:
        """The open successors of each expanded position of ``ps`` under its input whose
        successors have the smallest largest knowledge (then the fewest unexpanded ones), none
        of them dead; concatenated in the order of ``ps``."""
        f = self._f
        return _greedy_children_of(
            np.asarray(ps, np.int64),
            f["first"].view(),
            f["count"].view(),
            self.env_ptr.view(),
            self.env_succ.view(),
            f["dead"].view(),
            f["expanded"].view(),
            f["size"].view(),
        )

    # -- controller ---------------------------------------------------------------------------

    def mealy(self, choice: np.ndarray) -> MealyMachine:
        """The Mealy machine of a winning strategy; memory = the environment node reached."""
        n_obs = self.pr.system.n_observations
        action, nxt, bad = _mealy_tables(
            np.asarray(choice, np.int64),
            self.env_ptr.view(),
            self.env_succ.view(),
            self.env_obs.view(),
            self.env_input.view(),
            n_obs,
        )
        if bad >= 0:
            raise RuntimeError(f"strategy undefined at reachable position {bad}")
        return MealyMachine(len(action), n_obs, 0, action, nxt)


@njit(cache=True)
def _mealy_tables(choice, env_ptr, env_succ, env_obs, env_input, n_obs):
    """Memory states = environment nodes reached under ``choice`` from the root's (BFS order)."""
    n_env = len(env_ptr) - 1
    zid = np.full(n_env, -1, np.int64)
    order = np.empty(n_env, np.int64)
    zid[0] = 0
    order[0] = 0
    n = 1
    i = 0
    while i < n:
        e = order[i]
        i += 1
        for j in range(env_ptr[e], env_ptr[e + 1]):
            e2 = choice[env_succ[j]]
            if e2 < 0:
                return np.zeros((0, n_obs), np.int64), np.zeros((0, n_obs), np.int64), env_succ[j]
            if zid[e2] < 0:
                zid[e2] = n
                order[n] = e2
                n += 1
    action = np.full((n, n_obs), -1, np.int64)
    nxt = np.full((n, n_obs), -1, np.int64)
    for z in range(n):
        e = order[z]
        for j in range(env_ptr[e], env_ptr[e + 1]):
            e2 = choice[env_succ[j]]
            y = env_obs[j]
            action[z, y] = env_input[e2]
            nxt[z, y] = zid[e2]
    return action, nxt, -1
