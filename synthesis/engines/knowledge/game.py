"""The knowledge game: positions ``(K, O)``, their expansion, solving and strategy extraction.

Semantics and the soundness of its shortcuts: :mod:`synthesis.engines.knowledge`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from synthesis.controller.mealy import MealyMachine
from synthesis.engines.games.buchi import solve_buchi_game
from synthesis.engines.knowledge.product import KnowledgeProduct

INF = np.int64(1) << 60


@njit(cache=True)
def _expand(k_arr, o_arr, inputs, n_in, nq, ptr, codes, obs, mark, omark, srcmark):
    """Successors of ``(K, O)`` under each input in ``inputs`` and each observation.

    Returns ``(rec_u, rec_y, rec_start, data)``: record ``r`` is input ``rec_u[r]``,
    observation ``rec_y[r]`` and the key ``data[rec_start[r]:rec_start[r+1]]`` =
    ``[|K'|, K'..., O'...]`` (both sorted).
    """
    n_obs = obs.shape[1]
    src = o_arr if len(o_arr) > 0 else k_arr
    for e in src:
        srcmark[e] = True
    bound = 0
    for u in inputs:
        for e in k_arr:
            bound += ptr[e * n_in + u + 1] - ptr[e * n_in + u]
    kp = np.empty(bound + 1, np.int64)
    op = np.empty(bound + 1, np.int64)
    cap = (2 * bound + len(inputs)) * n_obs + 1
    data = np.empty(cap, np.int32)
    rec_u = np.empty(len(inputs) * n_obs, np.int64)
    rec_y = np.empty(len(inputs) * n_obs, np.int64)
    rec_start = np.empty(len(inputs) * n_obs + 1, np.int64)
    n_rec = 0
    w = 0
    for u in inputs:
        nk = 0
        no = 0
        for e in k_arr:
            src_e = srcmark[e]
            for j in range(ptr[e * n_in + u], ptr[e * n_in + u + 1]):
                c = codes[j]
                e2 = c >> 1
                if not mark[e2]:
                    mark[e2] = True
                    kp[nk] = e2
                    nk += 1
                if src_e and (c & 1) == 0 and not omark[e2]:
                    omark[e2] = True
                    op[no] = e2
                    no += 1
        ks = np.sort(kp[:nk])
        os_ = np.sort(op[:no])
        for i in range(nk):
            mark[kp[i]] = False
        for i in range(no):
            omark[op[i]] = False
        for y in range(n_obs):
            start = w
            w += 1
            cnt = 0
            for i in range(nk):
                if obs[ks[i] // nq, y]:
                    data[w] = ks[i]
                    w += 1
                    cnt += 1
            if cnt == 0:
                w = start
                continue
            data[start] = cnt
            for i in range(no):
                if obs[os_[i] // nq, y]:
                    data[w] = os_[i]
                    w += 1
            rec_u[n_rec] = u
            rec_y[n_rec] = y
            rec_start[n_rec] = start
            n_rec += 1
    rec_start[n_rec] = w
    for e in src:
        srcmark[e] = False
    return rec_u[:n_rec], rec_y[:n_rec], rec_start[: n_rec + 1], data[:w]


@njit(cache=True)
def _reach_good(n_pos, pos_ptr, pos_env, env_ptr, env_succ, win):
    """Positions reachable from position 0 through environment nodes whose successors all
    lie in ``win`` (the optimistic winning region), in BFS order."""
    seen = np.zeros(n_pos, np.bool_)
    order = np.empty(n_pos, np.int64)
    order[0] = 0
    seen[0] = True
    n = 1
    i = 0
    while i < n:
        p = order[i]
        i += 1
        for j in range(pos_ptr[p], pos_ptr[p + 1]):
            e = pos_env[j]
            ok = True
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


class _Grow:
    """A growable int64 array."""

    def __init__(self, cap: int = 1024) -> None:
        self.a = np.empty(cap, np.int64)
        self.n = 0

    def extend(self, values: Sequence[int] | np.ndarray) -> None:
        k = len(values)
        if self.n + k > len(self.a):
            new = np.empty(max(2 * len(self.a), self.n + k), np.int64)
            new[: self.n] = self.a[: self.n]
            self.a = new
        self.a[self.n : self.n + k] = values
        self.n += k

    def append(self, v: int) -> None:
        if self.n == len(self.a):
            new = np.empty(2 * len(self.a), np.int64)
            new[: self.n] = self.a[: self.n]
            self.a = new
        self.a[self.n] = v
        self.n += 1

    def view(self) -> np.ndarray:
        return self.a[: self.n]


class KnowledgeGame:
    """The explored part of the knowledge-breakpoint game of a system and a DBA.

    Position 0 is a virtual root whose single environment node leads to the initial positions
    (one per first observation). Every other position is a knowledge ``K`` with its breakpoint
    set ``O`` (sorted int arrays of pairs ``cell * |D| + q``).
    """

    def __init__(self, product: KnowledgeProduct, *, frontier_weight: int = 64) -> None:
        self.pr = product
        self.frontier_weight = frontier_weight
        self.index: dict[bytes, int] = {}
        self.K: list[np.ndarray] = [np.zeros(0, np.int32)]
        self.O: list[np.ndarray] = [np.zeros(0, np.int32)]
        self.expanded = [True]
        self.dead = [False]
        self.env_first = [0]
        self.env_count = [1]
        # numpy mirrors for the solver: expanded, dead, env_first, env_count, acc, |K|, recorded
        self._np = {
            k: _Grow() for k in ("expanded", "dead", "first", "count", "acc", "size", "rec")
        }
        for k, v in (("expanded", 1), ("dead", 0), ("first", 0), ("count", 1), ("acc", 0),
                     ("size", 0), ("rec", 1)):
            self._np[k].append(v)
        self.env_input = _Grow()
        self.env_ptr = _Grow()
        self.env_ptr.append(0)
        self.env_succ = _Grow()
        self.env_obs = _Grow()
        n_pairs = product.n * product.nq
        self._mark = np.zeros(n_pairs, bool)
        self._omark = np.zeros(n_pairs, bool)
        self._srcmark = np.zeros(n_pairs, bool)
        self.losing_by_min: dict[int, list[frozenset[int]]] = {}
        self.n_losing = 0
        self.max_knowledge = 0
        self.distinct_k: set[bytes] = set()
        # root
        sysm = product.system
        nq, q0s = product.nq, np.asarray(product.dba.initial, np.int64)
        init = np.unique(np.asarray(sysm.initial, np.int64))
        succ, obs = [], []
        for y in range(sysm.n_observations):
            cells = init[product.obs[init, y]]
            if len(cells) == 0:
                continue
            k_arr = np.sort((cells[:, None] * nq + q0s[None, :]).ravel()).astype(np.int32)
            data = np.concatenate(([len(k_arr)], k_arr, k_arr)).astype(np.int32)
            succ.append(self._intern(data))
            obs.append(y)
        self.env_input.append(-1)
        self.env_succ.extend(succ)
        self.env_obs.extend(obs)
        self.env_ptr.append(self.env_succ.n)

    # -- positions ----------------------------------------------------------------------------

    @property
    def n_positions(self) -> int:
        return len(self.K)

    def _intern(self, data: np.ndarray) -> int:
        key = data.tobytes()
        p = self.index.get(key)
        if p is not None:
            return p
        p = len(self.K)
        self.index[key] = p
        nk = int(data[0])
        k_arr = np.array(data[1 : 1 + nk])
        self.K.append(k_arr)
        self.O.append(np.array(data[1 + nk :]))
        self.expanded.append(False)
        self.dead.append(False)
        self.env_first.append(0)
        self.env_count.append(0)
        for k, v in (("expanded", 0), ("dead", 0), ("first", 0), ("count", 0),
                     ("acc", int(len(data) == 1 + nk)), ("size", nk), ("rec", 0)):
            self._np[k].append(v)
        self.max_knowledge = max(self.max_knowledge, nk)
        self.distinct_k.add(k_arr.tobytes())
        return p

    def subsumed(self, k_arr: np.ndarray) -> bool:
        """Does ``K`` contain a knowledge proved losing (or a pair losing with full view)?"""
        if not self.pr.win_pair[k_arr].all():
            return True
        if not self.losing_by_min:
            return False
        ks = None
        for e in k_arr.tolist():
            cands = self.losing_by_min.get(e)
            if cands:
                if ks is None:
                    ks = frozenset(k_arr.tolist())
                for c in cands:
                    if c <= ks:
                        return True
        return False

    def add_losing(self, k_arr: np.ndarray) -> None:
        if self.subsumed(k_arr):
            return
        s = frozenset(k_arr.tolist())
        self.losing_by_min.setdefault(min(s), []).append(s)
        self.n_losing += 1

    def expand(self, p: int) -> None:
        """Create the environment nodes of position ``p`` (or mark it dead)."""
        if self.expanded[p] or self.dead[p]:
            return
        k_arr = self.K[p]
        if self.subsumed(k_arr):
            self.dead[p] = True
            self._np["dead"].a[p] = 1
            return
        self.expanded[p] = True
        self._np["expanded"].a[p] = 1
        pr = self.pr
        allowed = np.flatnonzero(pr.safe[k_arr].all(axis=0))
        self.env_first[p] = self.env_input.n
        self.env_count[p] = len(allowed)
        self._np["first"].a[p] = self.env_input.n
        self._np["count"].a[p] = len(allowed)
        if len(allowed) == 0:
            return
        rec_u, rec_y, rec_start, data = _expand(
            k_arr.astype(np.int64),
            self.O[p].astype(np.int64),
            allowed.astype(np.int64),
            pr.n_in,
            pr.nq,
            pr.ptr,
            pr.codes,
            pr.obs,
            self._mark,
            self._omark,
            self._srcmark,
        )
        r = 0
        n_rec = len(rec_u)
        starts = rec_start.tolist()
        us = rec_u.tolist()
        ys = rec_y.tolist()
        for u in allowed.tolist():
            self.env_input.append(u)
            while r < n_rec and us[r] == u:
                s = self._intern(data[starts[r] : starts[r + 1]])
                self.env_succ.append(s)
                self.env_obs.append(ys[r])
                r += 1
            self.env_ptr.append(self.env_succ.n)

    # -- solving ------------------------------------------------------------------------------

    def arrays(self):
        first = self._np["first"].view()
        expanded = self._np["expanded"].view().astype(bool)
        count = np.where(expanded, self._np["count"].view(), 0)
        pos_ptr = np.concatenate(([0], np.cumsum(count)))
        total = int(pos_ptr[-1])
        pos_env = np.repeat(first - pos_ptr[:-1], count) + np.arange(total)
        acc = self._np["acc"].view().astype(bool)
        acc[0] = False
        dead = self._np["dead"].view().astype(bool)
        frontier = ~expanded & ~dead
        return pos_ptr, pos_env, acc, dead, frontier

    def record_losing(self, win: np.ndarray, frontier: np.ndarray) -> None:
        """Add the knowledges of newly proved losing positions to the antichain."""
        rec = self._np["rec"].view()
        dead = self._np["dead"].view().astype(bool)
        new = np.flatnonzero(~win & ~frontier & ~dead & (rec == 0))
        rec[new] = 1
        for p in new.tolist():
            self.add_losing(self.K[p])

    def good_frontier(self, win: np.ndarray) -> np.ndarray:
        """Frontier positions reachable from the root inside the optimistic winning region."""
        pos_ptr, pos_env, _, _, frontier = self.arrays()
        order = _reach_good(
            len(frontier), pos_ptr, pos_env, self.env_ptr.view(), self.env_succ.view(), win
        )
        return order[frontier[order]]

    def solve(self, optimistic: bool):
        pos_ptr, pos_env, acc, dead, frontier = self.arrays()
        n = len(acc)
        if optimistic:
            fcost = self.frontier_weight * self._np["size"].view()
            fw, fl = frontier, dead
        else:
            fcost = np.zeros(n, np.int64)
            fw, fl = np.zeros(n, bool), dead | frontier
        win, choice, cost = solve_buchi_game(
            pos_ptr, pos_env, self.env_ptr.view(), self.env_succ.view(), acc, fw, fl, fcost
        )
        return win, choice, cost, frontier

    def strategy_reach(self, choice: np.ndarray) -> list[int]:
        """Positions reachable from the root under ``choice`` (BFS order)."""
        seen = {0}
        order = [0]
        i = 0
        eptr = self.env_ptr.a
        esucc = self.env_succ.a
        while i < len(order):
            p = order[i]
            i += 1
            e = int(choice[p]) if p else 0
            if e < 0:
                continue
            for s in esucc[eptr[e] : eptr[e + 1]].tolist():
                if s not in seen:
                    seen.add(s)
                    order.append(s)
        return order

    def greedy_children(self, p: int) -> list[int]:
        """Frontier successors of the input of ``p`` whose successors have the smallest |K|."""
        best, best_key = None, None
        eptr, esucc = self.env_ptr.a, self.env_succ.a
        for e in range(self.env_first[p], self.env_first[p] + self.env_count[p]):
            succ = esucc[eptr[e] : eptr[e + 1]].tolist()
            if any(self.dead[s] for s in succ):
                continue
            key = (max(len(self.K[s]) for s in succ), sum(not self.expanded[s] for s in succ))
            if best_key is None or key < best_key:
                best, best_key = succ, key
        if best is None:
            return []
        return [s for s in best if not self.expanded[s] and not self.dead[s]]

    # -- controller ---------------------------------------------------------------------------

    def mealy(self, choice: np.ndarray) -> MealyMachine:
        """The Mealy machine of a winning strategy; memory = the environment node reached."""
        n_obs = self.pr.system.n_observations
        eptr, esucc, eobs = self.env_ptr.a, self.env_succ.a, self.env_obs.a
        einp = self.env_input.a
        zid = {0: 0}
        order = [0]
        rows_a: list[np.ndarray] = []
        rows_n: list[np.ndarray] = []
        i = 0
        while i < len(order):
            e = order[i]
            i += 1
            ra = np.full(n_obs, -1, np.int64)
            rn = np.full(n_obs, -1, np.int64)
            for j in range(eptr[e], eptr[e + 1]):
                s, y = int(esucc[j]), int(eobs[j])
                e2 = int(choice[s])
                if e2 < 0:
                    raise RuntimeError(f"strategy undefined at reachable position {s}")
                z2 = zid.get(e2)
                if z2 is None:
                    z2 = len(order)
                    zid[e2] = z2
                    order.append(e2)
                ra[y] = einp[e2]
                rn[y] = z2
            rows_a.append(ra)
            rows_n.append(rn)
        return MealyMachine(len(order), n_obs, 0, np.array(rows_a), np.array(rows_n))
