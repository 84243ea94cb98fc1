"""Output-feedback synthesis by a knowledge game with Miyano-Hayashi breakpoints.

For a task that a deterministic Buchi automaton ``D`` expresses (Manna-Pnueli class recurrence
or below: safety, reachability, recurrence, response), the output-feedback problem on a finite
system ``S^`` is turned into a Buchi game with *perfect* information whose positions are pairs
``(K, O)``; no bound on the controller's memory is needed and the verdict is exact.

Semantics (the same as :mod:`synthesis.certificate` and the SAT engine)
-----------------------------------------------------------------------
The closed loop starts in some ``x0`` of ``X^_0``. At step ``k`` the controller observes some
``y_k`` in ``H^(x_k)``, applies ``u_k`` (which must be enabled in ``x_k``) and the system moves to
some ``x_{k+1}`` in ``F^(x_k, u_k)``. The task word is ``v_0 v_1 ...`` with ``v_k`` any valuation
of ``x_k`` (every one must be fine), read by ``D`` on the transition out of step ``k``.

Knowledge. A *pair* ``e = x * |D| + q`` is a cell with the ``D``-state reached *before* reading
the cell's valuation. After the observations ``y_0 .. y_k`` and inputs ``u_0 .. u_{k-1}`` the
controller's knowledge ``K`` is the set of pairs ``(x_k, q_k)`` of all runs of ``S^ x D``
consistent with them:

- initially, for the first observation ``y0``: ``K0 = {(x0, q0) : x0 in X^_0, y0 in H^(x0)}``;
- the *post* of ``K`` under ``u`` is ``{(x', D(q, v)) : (x, q) in K, v a valuation of x,
  x' in F^(x, u)}``; the transition ``q -> D(q, v)`` is accepting or not;
- the next observation ``y'`` keeps the pairs whose cell may emit it:
  ``K' = {(x', q') in post : y' in H^(x')}`` (the environment chooses any ``y'`` with ``K'``
  non-empty).

``u`` is allowed in ``K`` only if it is enabled in every cell of ``K`` (Def. ``IBlock``).

Breakpoints (Miyano-Hayashi). ``O`` is the subset of ``K`` of the runs that have not taken an
accepting transition since the last breakpoint: ``O' = {(x', q') : (x, q) in S, q -> q' not
accepting, ...}`` filtered by ``y'`` like ``K'``, where ``S = O`` if ``O`` is non-empty and
``S = K`` if ``O`` is empty (a breakpoint: every run owes an acceptance again). The initial
position has ``O0 = K0``. Every run of the closed loop takes infinitely many accepting
transitions iff ``O`` is empty infinitely often (Konig's lemma on the finitely branching DAG
of runs), so the controller wins iff it wins the Buchi game "visit positions with ``O`` empty
infinitely often" played on positions ``(K, O)``: the controller picks an allowed input, the
environment picks the next observation.

Soundness of the shortcuts used:

- Full-observation pruning. A pair that loses the full-observation game on ``S^ x D`` (the
  controller sees the cell) loses in every knowledge that contains it, so inputs that can lead
  some pair of ``K`` into such a pair are never offered. This also removes every run that
  reaches the rejecting sink of ``D``.
- Subsumption. If ``K`` loses, every ``K'' >= K`` loses (the runs of ``K`` are among those of
  ``K''``); the winning of ``(K, O)`` does not depend on ``O`` (Buchi is prefix-independent).
  Positions whose knowledge contains a knowledge proved losing are not expanded.
- Partial exploration. The explored part is solved with unexplored positions counted as winning
  (then a loss of the initial position is real) and as losing (then a win is real).

Exploration. Each round solves the optimistic game (frontier = winning) and follows its
strategy from the initial position; the frontier positions that strategy reaches are expanded
(cheapest first: the strategy minimises the worst-case cost of reaching an accepting or frontier
position, a frontier position costing in proportion to ``|K|``), then speculatively the cheapest
successors of those. The search stops as soon as the initial position is decided.

Controller. The memory of the extracted Mealy machine is the position the controller is in after
its move (``(K, O)`` and input); on an observation it moves to the next position and outputs the
strategy's input there. The machine is then minimised (:mod:`synthesis.minimize`).

Tasks without a deterministic Buchi automaton go to the knowledge-counting safety game of
:mod:`synthesis.knowledge_counting` (route ``"counting"``).

The same Buchi solver decides plain LTL synthesis (:func:`ltlsynt_knowledge`): full
observation, so the knowledge is a single automaton state; formulas without a DBA are solved on
Spot's deterministic parity automaton with Zielonka's algorithm (route ``"parity"``).
"""

from __future__ import annotations

import heapq
import resource
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit

from synthesis.finite_system import FiniteSystem
from synthesis.mealy import MealyMachine
from synthesis.result import SynthesisResult

__all__ = ["solve", "ltlsynt_knowledge", "solve_buchi_game", "KnowledgeGame", "peak_rss_mib"]

INF = np.int64(1) << 60


def peak_rss_mib() -> float:
    """Peak resident set size of this process in MiB."""
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1024.0 if sys.platform != "darwin" else r / 2**20


# ---------------------------------------------------------------------------------------------
# Generic Buchi game solver on an explicit graph
# ---------------------------------------------------------------------------------------------
#
# Controller positions p own environment nodes pos_env[pos_ptr[p]:pos_ptr[p+1]] (one per input);
# environment node e has successor positions env_succ[env_ptr[e]:env_ptr[e+1]]. An environment
# node may be owned by several positions. The controller wins a play that visits acc positions
# infinitely often. forced_win positions are winning sinks (counted accepting), forced_lose
# positions never win.


@njit(cache=True)
def _reverse(n_src: int, ptr: np.ndarray, idx: np.ndarray, n_dst: int):
    cnt = np.zeros(n_dst + 1, np.int64)
    for j in range(len(idx)):
        cnt[idx[j] + 1] += 1
    for i in range(n_dst):
        cnt[i + 1] += cnt[i]
    out = np.empty(len(idx), np.int64)
    fill = cnt[:-1].copy()
    for s in range(n_src):
        for j in range(ptr[s], ptr[s + 1]):
            d = idx[j]
            out[fill[d]] = s
            fill[d] += 1
    return cnt, out


@njit(cache=True)
def _buchi_kernel(
    n_pos, pos_ptr, pos_env, env_ptr, env_succ, acc, forced_win, forced_lose, front_cost
):
    n_env = len(env_ptr) - 1
    own_ptr, own = _reverse(n_pos, pos_ptr, pos_env, n_env)
    rev_ptr, rev = _reverse(n_env, env_ptr, env_succ, n_pos)
    z = ~forced_lose
    env_ok = np.zeros(n_env, np.bool_)
    cnt = np.zeros(n_env, np.int64)
    in_y = np.zeros(n_pos, np.bool_)
    cost = np.full(n_pos, INF, np.int64)
    choice = np.full(n_pos, -1, np.int64)
    is_target = np.zeros(n_pos, np.bool_)
    iterations = 0
    while True:
        iterations += 1
        for e in range(n_env):
            ok = True
            for j in range(env_ptr[e], env_ptr[e + 1]):
                if not z[env_succ[j]]:
                    ok = False
                    break
            env_ok[e] = ok
            cnt[e] = env_ptr[e + 1] - env_ptr[e]
        in_y[:] = False
        cost[:] = INF
        choice[:] = -1
        is_target[:] = False
        # Dial's bucket queue over integer costs (pushes at cost c + 1 >= current cost)
        max_c = np.int64(0)
        n_t = 0
        for p in range(n_pos):
            if not z[p]:
                continue
            if forced_win[p]:
                is_target[p] = True
                max_c = max(max_c, np.int64(front_cost[p]))
                n_t += 1
            elif acc[p]:
                for j in range(pos_ptr[p], pos_ptr[p + 1]):
                    if env_ok[pos_env[j]]:
                        is_target[p] = True
                        n_t += 1
                        break
        n_b = max_c + n_pos + 2
        head = np.full(n_b, -1, np.int64)
        cap = n_t + len(pos_env) + 1
        it_p = np.empty(cap, np.int64)
        it_e = np.empty(cap, np.int64)
        it_next = np.empty(cap, np.int64)
        n_it = 0
        for p in range(n_pos):
            if is_target[p]:
                c0 = np.int64(front_cost[p]) if forced_win[p] else np.int64(0)
                it_p[n_it] = p
                it_e[n_it] = -1
                it_next[n_it] = head[c0]
                head[c0] = n_it
                n_it += 1
        c = np.int64(0)
        while c < n_b:
            k = head[c]
            if k < 0:
                c += 1
                continue
            head[c] = it_next[k]
            p = it_p[k]
            if in_y[p]:
                continue
            in_y[p] = True
            cost[p] = c
            choice[p] = it_e[k]
            for j in range(rev_ptr[p], rev_ptr[p + 1]):
                e2 = rev[j]
                cnt[e2] -= 1
                if cnt[e2] == 0:
                    for kk in range(own_ptr[e2], own_ptr[e2 + 1]):
                        p2 = own[kk]
                        if not in_y[p2] and not forced_lose[p2] and c + 1 < n_b:
                            it_p[n_it] = p2
                            it_e[n_it] = e2
                            it_next[n_it] = head[c + 1]
                            head[c + 1] = n_it
                            n_it += 1
        same = True
        for p in range(n_pos):
            if in_y[p] != z[p]:
                same = False
                break
        z[:] = in_y
        if same:
            break
    # target positions: any environment node staying in the winning region, cheapest first
    for p in range(n_pos):
        if is_target[p] and not forced_win[p]:
            best = INF
            for j in range(pos_ptr[p], pos_ptr[p + 1]):
                e = pos_env[j]
                if not env_ok[e]:
                    continue
                m = np.int64(0)
                for k in range(env_ptr[e], env_ptr[e + 1]):
                    m = max(m, cost[env_succ[k]])
                if m < best:
                    best = m
                    choice[p] = e
    return z, choice, cost, iterations


def solve_buchi_game(
    pos_ptr: np.ndarray,
    pos_env: np.ndarray,
    env_ptr: np.ndarray,
    env_succ: np.ndarray,
    acc: np.ndarray,
    forced_win: np.ndarray | None = None,
    forced_lose: np.ndarray | None = None,
    front_cost: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve the Buchi game (controller wants ``acc`` positions infinitely often).

    Returns ``(win, choice, cost)``: the controller's winning region, a winning strategy (the
    environment node to move to, ``-1`` outside the region and at ``forced_win`` positions)
    and the strategy's worst-case cost of reaching the next accepting/forced-win position.
    """
    n = len(acc)
    fw = np.zeros(n, bool) if forced_win is None else np.asarray(forced_win, bool)
    fl = np.zeros(n, bool) if forced_lose is None else np.asarray(forced_lose, bool)
    fc = np.zeros(n, np.int64) if front_cost is None else np.asarray(front_cost, np.int64)
    win, choice, cost, _ = _buchi_kernel(
        n,
        np.asarray(pos_ptr, np.int64),
        np.asarray(pos_env, np.int64),
        np.asarray(env_ptr, np.int64),
        np.asarray(env_succ, np.int64),
        np.asarray(acc, bool),
        fw,
        fl,
        fc,
    )
    return win, choice, cost


# ---------------------------------------------------------------------------------------------
# The product S^ x D
# ---------------------------------------------------------------------------------------------


@dataclass
class _Aut:
    """A complete automaton read universally, as CSR tables: the transitions of state ``q`` on
    letter ``v`` are ``(tq[j], tacc[j])`` for ``j`` in ``tptr[q * n_letters + v] ..``;
    ``tacc`` marks accepting transitions (a DBA has exactly one transition per letter)."""

    n_states: int
    initial: tuple[int, ...]
    n_letters: int
    tptr: np.ndarray
    tq: np.ndarray
    tacc: np.ndarray

    @classmethod
    def from_rows(cls, n_states, initial, rows) -> _Aut:
        """``rows[q][v]`` = iterable of ``(q2, accepting)``."""
        ptr, tq, ta = [0], [], []
        for q in range(n_states):
            for trans in rows[q]:
                for q2, a in trans:
                    tq.append(int(q2))
                    ta.append(bool(a))
                ptr.append(len(tq))
        n_letters = len(rows[0]) if n_states else 1
        return cls(
            n_states,
            tuple(int(q) for q in initial),
            n_letters,
            np.asarray(ptr, np.int64),
            np.asarray(tq, np.int64),
            np.asarray(ta, bool),
        )


def _dba(formula: str, propositions: Sequence[str]) -> _Aut | None:
    from synthesis.automata import deterministic_buchi

    aut = deterministic_buchi(formula, tuple(propositions))
    if aut is None:
        return None
    return _Aut.from_rows(aut.n_states, aut.initial[:1], aut.edges)


@njit(cache=True)
def _product_codes(n, nq, n_in, succ_ptr, succ_idx, valid, tptr, tq, tacc):
    """CSR over (pair, input) of product successor codes ``2 * pair' + accepting``."""
    n_letters = valid.shape[1]
    n_pairs = n * nq
    tcount = np.zeros(n_pairs, np.int64)
    seen = np.zeros(2 * nq, np.bool_)
    buf = np.empty(2 * nq, np.int64)
    # first pass: sizes
    for x in range(n):
        for q in range(nq):
            e = x * nq + q
            k = 0
            for v in range(n_letters):
                if valid[x, v]:
                    for j in range(tptr[q * n_letters + v], tptr[q * n_letters + v + 1]):
                        c = 2 * tq[j] + (1 if tacc[j] else 0)
                        if not seen[c]:
                            seen[c] = True
                            buf[k] = c
                            k += 1
            for i in range(k):
                seen[buf[i]] = False
            tcount[e] = k
    tstart = np.zeros(n_pairs + 1, np.int64)
    for e in range(n_pairs):
        tstart[e + 1] = tstart[e] + tcount[e]
    tcodes = np.empty(tstart[-1], np.int64)
    for x in range(n):
        for q in range(nq):
            e = x * nq + q
            k = tstart[e]
            for v in range(n_letters):
                if valid[x, v]:
                    for j in range(tptr[q * n_letters + v], tptr[q * n_letters + v + 1]):
                        c = 2 * tq[j] + (1 if tacc[j] else 0)
                        if not seen[c]:
                            seen[c] = True
                            tcodes[k] = c
                            k += 1
            for i in range(tstart[e], k):
                seen[tcodes[i]] = False
    ptr = np.zeros(n_pairs * n_in + 1, np.int64)
    for e in range(n_pairs):
        x = e // nq
        for u in range(n_in):
            p = x * n_in + u
            ptr[e * n_in + u + 1] = ptr[e * n_in + u] + (succ_ptr[p + 1] - succ_ptr[p]) * tcount[e]
    codes = np.empty(ptr[-1], np.int64)
    for e in range(n_pairs):
        x = e // nq
        for u in range(n_in):
            p = x * n_in + u
            w = ptr[e * n_in + u]
            for j in range(succ_ptr[p], succ_ptr[p + 1]):
                x2 = succ_idx[j]
                for k in range(tstart[e], tstart[e + 1]):
                    c = tcodes[k]
                    codes[w] = 2 * (x2 * nq + (c >> 1)) + (c & 1)
                    w += 1
    return ptr, codes


@njit(cache=True)
def _safe_inputs(n_pairs, n_in, ptr, codes, win_pair):
    safe = np.zeros((n_pairs, n_in), np.bool_)
    for e in range(n_pairs):
        for u in range(n_in):
            s, t = ptr[e * n_in + u], ptr[e * n_in + u + 1]
            if t == s:
                continue
            ok = True
            for j in range(s, t):
                if not win_pair[codes[j] >> 1]:
                    ok = False
                    break
            safe[e, u] = ok
    return safe


class _Product:
    """``S^ x D`` with product successor tables and the full-observation winning pairs."""

    def __init__(self, system: FiniteSystem, dba: _Aut) -> None:
        self.system = system
        self.dba = dba
        n, nq, m = system.n_states, dba.n_states, system.n_inputs
        self.n, self.nq, self.n_in = n, nq, m
        k = len(system.propositions)
        weights = (1 << np.arange(k)).astype(np.int64)
        may = system.pred_may.astype(np.int64) @ weights if k else np.zeros(n, np.int64)
        must = system.pred_must.astype(np.int64) @ weights if k else np.zeros(n, np.int64)
        letters = np.arange(1 << k, dtype=np.int64)
        valid = ((letters[None, :] & ~may[:, None]) == 0) & (
            (letters[None, :] & must[:, None]) == must[:, None]
        )
        self.ptr, self.codes = _product_codes(
            n,
            nq,
            m,
            np.asarray(system.succ_ptr, np.int64),
            np.asarray(system.succ_idx, np.int64),
            valid,
            dba.tptr,
            dba.tq,
            dba.tacc,
        )
        self.obs = np.ascontiguousarray(system.observations, dtype=bool)
        self.win_pair = self._full_observation()
        self.safe = _safe_inputs(n * nq, m, self.ptr, self.codes, self.win_pair)

    def _full_observation(self) -> np.ndarray:
        """Pairs winning the perfect-information game (positions ``2 * pair + accepting``)."""
        n_pairs, m = self.n * self.nq, self.n_in
        counts = np.diff(self.ptr)
        nonempty = counts > 0
        env_ptr = np.append(self.ptr[:-1][nonempty], self.ptr[-1])
        env_per_pair = nonempty.reshape(n_pairs, m).sum(axis=1)
        env_first = np.concatenate(([0], np.cumsum(env_per_pair)[:-1]))
        pos_counts = np.repeat(env_per_pair, 2)
        pos_ptr = np.concatenate(([0], np.cumsum(pos_counts)))
        pos_first = np.repeat(env_first, 2)
        total = int(pos_ptr[-1])
        pos_env = np.repeat(pos_first - pos_ptr[:-1], pos_counts) + np.arange(total)
        acc = (np.arange(2 * n_pairs) & 1) == 1
        win, _, _ = solve_buchi_game(pos_ptr, pos_env, env_ptr, self.codes, acc)
        return win[0::2] & win[1::2]


# ---------------------------------------------------------------------------------------------
# The knowledge game
# ---------------------------------------------------------------------------------------------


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

    def __init__(self, product: _Product, *, frontier_weight: int = 64) -> None:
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


def _explore(
    game: KnowledgeGame,
    deadline: float | None,
    progress: bool,
    max_positions: int | None,
    batch_fraction: float,
    fill: bool = False,
    pessimistic_every: int = 8,
) -> tuple[bool | None, np.ndarray | None, dict[str, object]]:
    rounds = 0
    t0 = time.perf_counter()
    t_solve = 0.0
    t_expand = 0.0

    def info(**kw: object) -> dict[str, object]:
        return {
            "rounds": rounds,
            "solve_seconds": round(t_solve, 3),
            "expand_seconds": round(t_expand, 3),
            **kw,
        }

    while True:
        rounds += 1
        ts = time.perf_counter()
        win_o, choice_o, _, frontier = game.solve(optimistic=True)
        # record the losing knowledges (real: the frontier counted winning)
        game.record_losing(win_o, frontier)
        if not win_o[0]:
            t_solve += time.perf_counter() - ts
            return False, None, info()
        reach = game.strategy_reach(choice_o)
        todo = [p for p in reach if frontier[p]]
        if not todo:
            # the optimistic strategy never leaves the explored part: it is a real win
            t_solve += time.perf_counter() - ts
            return True, choice_o, info()
        if rounds % pessimistic_every == 0:
            win_p, choice_p, _, _ = game.solve(optimistic=False)
            if win_p[0]:
                t_solve += time.perf_counter() - ts
                return True, choice_p, info()
        t_solve += time.perf_counter() - ts
        if deadline is not None and time.perf_counter() > deadline:
            return None, None, info(stopped="timeout")
        if max_positions is not None and game.n_positions > max_positions:
            return None, None, info(stopped="max_positions")
        te = time.perf_counter()
        quota = max(len(todo), int(batch_fraction * game.n_positions), 16)
        todo.sort(key=lambda p: len(game.K[p]))
        heap = [(len(game.K[p]), i, p) for i, p in enumerate(todo)]
        heapq.heapify(heap)
        done = 0
        tick = len(heap)
        while heap and done < quota:
            _, _, p = heapq.heappop(heap)
            if game.expanded[p] or game.dead[p]:
                continue
            game.expand(p)
            done += 1
            if game.expanded[p]:
                for c in game.greedy_children(p):
                    tick += 1
                    heapq.heappush(heap, (len(game.K[c]) + 1, tick, c))
        if done < quota and fill:
            # fill the batch with the smallest-|K| frontier positions that the optimistic
            # winning region reaches (nearest first among equals)
            cand = game.good_frontier(win_o).tolist()
            cand = [p for p in cand if not game.expanded[p] and not game.dead[p]]
            cand.sort(key=lambda p: len(game.K[p]))
            for p in cand[: quota - done]:
                game.expand(p)
                done += 1
        t_expand += time.perf_counter() - te
        if progress:
            print(
                f"[knowledge] round {rounds}: {game.n_positions} positions, "
                f"{done} expanded, strategy frontier {len(todo)}, losing {game.n_losing}, "
                f"max |K| {game.max_knowledge}, {time.perf_counter() - t0:.1f} s",
                file=sys.stderr,
            )


# ---------------------------------------------------------------------------------------------
# Entry points
# ---------------------------------------------------------------------------------------------


def run_knowledge_game(
    system: FiniteSystem,
    aut: _Aut,
    *,
    deadline: float | None = None,
    progress: bool = False,
    max_positions: int | None = None,
    frontier_weight: int = 64,
    batch_fraction: float = 0.25,
    minimize: bool = True,
    fill: bool = False,
    pessimistic_every: int = 8,
) -> tuple[bool | None, MealyMachine | None, dict[str, object]]:
    """Explore and solve the knowledge game of ``system`` and the universally read automaton
    ``aut`` (Buchi: accepting transitions infinitely often on every run)."""
    t0 = time.perf_counter()
    product = _Product(system, aut)
    t_product = time.perf_counter() - t0
    game = KnowledgeGame(product, frontier_weight=frontier_weight)
    verdict, choice, info = _explore(
        game, deadline, progress, max_positions, batch_fraction, fill, pessimistic_every
    )
    mealy = None
    report: dict[str, object] = {
        "realizable": verdict,
        "automaton_states": aut.n_states,
        "product_pairs": int(product.n * product.nq),
        "full_observation_winning_pairs": int(product.win_pair.sum()),
        "positions_explored": int(sum(game.expanded)) - 1,
        "positions": game.n_positions - 1,
        "knowledge_sets": len(game.distinct_k),
        "max_knowledge": game.max_knowledge,
        "losing_knowledges": game.n_losing,
        "product_seconds": round(t_product, 4),
        **info,
    }
    if verdict and choice is not None:
        raw = game.mealy(choice)
        report["controller_states_raw"] = raw.n_states
        reach = game.strategy_reach(choice)
        report["max_knowledge_strategy"] = max((len(game.K[p]) for p in reach if p), default=0)
        if minimize:
            from synthesis.minimize import minimize_mealy

            mealy = minimize_mealy(raw)
        else:
            mealy = raw
        report["controller_states"] = mealy.n_states
    return verdict, mealy, report


def solve(
    system: FiniteSystem,
    formula: str,
    *,
    timeout: float | None = None,
    progress: bool = False,
    max_positions: int | None = None,
    frontier_weight: int = 64,
    batch_fraction: float = 0.25,
    minimize: bool = True,
    fill: bool = False,
    pessimistic_every: int = 8,
    **options: object,
) -> SynthesisResult:
    """Synthesize an output-feedback controller with the knowledge-breakpoint game.

    Options: ``max_positions`` (stop undecided beyond this many positions), ``frontier_weight``
    (cost per pair of an unexplored position in the search heuristic), ``batch_fraction``
    (positions expanded per round, as a fraction of those explored), ``minimize``. Tasks with no
    deterministic Buchi automaton are passed to :mod:`synthesis.knowledge_counting` with the
    remaining options.
    """
    from synthesis.ltl import parse_formula

    t0 = time.perf_counter()
    system.validate()
    parse_formula(formula, system.propositions)
    dba = _dba(formula, system.propositions)
    if dba is None:
        from synthesis.knowledge_counting import solve as solve_counting

        res = solve_counting(system, formula, timeout=timeout, progress=progress, **options)
        res.report["engine"] = "knowledge"
        res.report["route"] = (
            "counting: the task has no deterministic Buchi automaton (Manna-Pnueli class above "
            "recurrence), so the knowledge-counting safety game with k raised stepwise is used"
        )
        return res
    deadline = None if timeout is None else t0 + timeout
    verdict, mealy, report = run_knowledge_game(
        system,
        dba,
        deadline=deadline,
        progress=progress,
        max_positions=max_positions,
        frontier_weight=frontier_weight,
        batch_fraction=batch_fraction,
        minimize=minimize,
        fill=fill,
        pessimistic_every=pessimistic_every,
    )
    report = {"engine": "knowledge", "route": "breakpoint", **report}
    report["seconds"] = round(time.perf_counter() - t0, 4)
    report["peak_rss_mib"] = round(peak_rss_mib(), 1)
    return SynthesisResult(verdict, mealy, report)


# ---------------------------------------------------------------------------------------------
# Toy grid instances (tests and benchmarks; the environments build the real abstractions)
# ---------------------------------------------------------------------------------------------

_DIRS8 = ((1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1))


def grid_robot_system(
    n: int,
    *,
    headings: int = 0,
    tile: int = 2,
    colours: int = 3,
    density: float = 0.8,
    seed: int = 0,
    disturbance: bool = True,
    obstacles: Sequence[tuple[int, int]] = (),
    pickup: Sequence[tuple[int, int]] | None = None,
    dropoff: Sequence[tuple[int, int]] | None = None,
    start: Sequence[tuple[int, int]] | None = None,
    start_headings: Sequence[int] | None = None,
    ambiguous: float = 0.0,
    m: int | None = None,
    pattern: str = "random",
) -> FiniteSystem:
    """A grid robot on ``n x m`` cells with colour tiles, for tests and benchmarks.

    ``headings = 0``: a point robot with inputs E, N, W, S. ``headings`` = 4 or 8: a robot with
    a heading and inputs forward, left, right (turns in place by one heading step). With
    ``disturbance`` a move lands on the intended cell or its neighbour to the left of the
    motion. Moves that may leave the grid are not enabled. The floor is ``tile x tile``
    tiles, each coloured (one of ``colours - 1`` colours) with probability ``density``; a
    fraction ``ambiguous`` of the cells on a tile edge may also read the neighbouring colour.
    ``pattern="latin"`` colours tile ``(i, j)`` with ``(i + 2 j) mod colours`` instead (with 5
    colours no two touching tiles, even at a corner, share a colour, as in ``tiles4x4``).
    Propositions ``dropoff, obstacle, pickup``; the default task is
    ``G !obstacle & G F pickup & G F dropoff``.
    """
    from synthesis.finite_system import from_successor_lists

    m = n if m is None else m
    rng = np.random.default_rng(seed)
    nt_x, nt_y = -(-n // tile), -(-m // tile)
    if pattern == "latin":
        ti, tj = np.meshgrid(np.arange(nt_x), np.arange(nt_y), indexing="ij")
        tile_col = (ti + 2 * tj) % colours
    elif pattern == "random":
        tile_col = np.where(
            rng.random((nt_x, nt_y)) < density, rng.integers(1, colours, (nt_x, nt_y)), 0
        )
    else:
        raise ValueError(f"unknown tile pattern {pattern!r}; known: random, latin")
    pickup = [(0, 0), (1, 0), (0, 1), (1, 1)] if pickup is None else list(pickup)
    dropoff = (
        [(n - 1, m - 1), (n - 2, m - 1), (n - 1, m - 2), (n - 2, m - 2)]
        if dropoff is None
        else list(dropoff)
    )
    start = [(n // 2, m // 2)] if start is None else list(start)
    nh = max(headings, 1)
    if headings not in (0, 4, 8):
        raise ValueError(f"headings must be 0, 4 or 8, got {headings}")
    step = 8 // nh if headings else 2
    n_cells = n * m * nh

    def cid(i: int, j: int, h: int = 0) -> int:
        return (j * n + i) * nh + h

    def move(i: int, j: int, d: int) -> list[tuple[int, int]] | None:
        di, dj = _DIRS8[d % 8]
        out = [(i + di, j + dj)]
        if disturbance:
            li, lj = _DIRS8[(d + (2 if headings != 8 else 2)) % 8]
            out.append((i + di + li, j + dj + lj))
        if any(not (0 <= a < n and 0 <= b < m) for a, b in out):
            return None
        return out

    succ: list[list[list[int]]] = []
    for j in range(m):
        for i in range(n):
            for h in range(nh):
                row: list[list[int]] = []
                if headings == 0:
                    for d in (0, 2, 4, 6):
                        t = move(i, j, d)
                        row.append([] if t is None else [cid(a, b) for a, b in t])
                else:
                    t = move(i, j, h * step)
                    row.append([] if t is None else [cid(a, b, h) for a, b in t])
                    row.append([cid(i, j, (h + 1) % nh)])
                    row.append([cid(i, j, (h - 1) % nh)])
                succ.append(row)
    obs = np.zeros((n_cells, colours), bool)
    props = ("dropoff", "obstacle", "pickup")
    may = np.zeros((n_cells, 3), bool)
    obst = set(map(tuple, obstacles))
    for j in range(m):
        for i in range(n):
            c = tile_col[i // tile, j // tile]
            cs = {int(c)}
            if ambiguous > 0:
                for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    a, b = i + di, j + dj
                    inside = 0 <= a < n and 0 <= b < m
                    other = (a // tile, b // tile) != (i // tile, j // tile)
                    if inside and other and rng.random() < ambiguous:
                        cs.add(int(tile_col[a // tile, b // tile]))
            for h in range(nh):
                x = cid(i, j, h)
                obs[x, sorted(cs)] = True
                may[x] = ((i, j) in dropoff, (i, j) in obst, (i, j) in pickup)
    hs = range(nh) if start_headings is None else start_headings
    init = [cid(i, j, h) for i, j in start for h in hs]
    names = ("E", "N", "W", "S") if headings == 0 else ("forward", "left", "right")
    return from_successor_lists(
        succ,
        obs,
        props,
        may,
        may.copy(),
        init,
        input_names=names,
        observation_names=tuple(f"colour{c}" for c in range(colours)),
        meta={"toy": "grid_robot", "n": n, "m": m, "headings": headings, "seed": seed},
    )


DEFAULT_TASK = "G !obstacle & G F pickup & G F dropoff"


# ---------------------------------------------------------------------------------------------
# Plain LTL synthesis (full observation: the knowledge is one automaton state)
# ---------------------------------------------------------------------------------------------


def _strategy_mealy(
    env_ptr: np.ndarray,
    env_succ: np.ndarray,
    env_obs: np.ndarray,
    env_input: np.ndarray,
    choice: dict[int, int] | np.ndarray,
    root_env: int,
    n_obs: int,
) -> MealyMachine:
    """Mealy machine of a positional strategy; memory = the environment node reached."""
    zid = {root_env: 0}
    order = [root_env]
    rows_a, rows_n = [], []
    i = 0
    while i < len(order):
        e = order[i]
        i += 1
        ra = np.full(n_obs, -1, np.int64)
        rn = np.full(n_obs, -1, np.int64)
        for j in range(int(env_ptr[e]), int(env_ptr[e + 1])):
            s, y = int(env_succ[j]), int(env_obs[j])
            e2 = int(choice[s])
            if e2 < 0:
                raise RuntimeError(f"strategy undefined at reachable position {s}")
            if e2 not in zid:
                zid[e2] = len(order)
                order.append(e2)
            ra[y] = env_input[e2]
            rn[y] = zid[e2]
        rows_a.append(ra)
        rows_n.append(rn)
    return MealyMachine(len(order), n_obs, 0, np.array(rows_a), np.array(rows_n))


def _parity_automaton(formula: str, props: Sequence[str]):
    """Spot's deterministic complete parity automaton (max even, one colour per edge) as
    ``(n_states, initial, nxt[q, letter], colour[q, letter])``; letter bit i = props[i]."""
    import spot
    from spot import buddy

    from synthesis.ltl import parse_formula

    f = parse_formula(str(formula), props)
    aut = spot.translate(f, "parity", "deterministic", "complete", "colored")
    aut = spot.change_parity(aut, spot.parity_kind_max, spot.parity_style_even)
    ok, is_max, is_odd = aut.acc().is_parity(True)
    if not (ok and is_max and not is_odd):  # pragma: no cover - Spot contract
        raise RuntimeError(f"unexpected parity acceptance {aut.acc()}")
    bdict = aut.get_dict()
    var = {str(a): bdict.varnum(a) for a in aut.ap()}
    nq, nl = aut.num_states(), 1 << len(props)
    nxt = np.full((nq, nl), -1, np.int64)
    col = np.zeros((nq, nl), np.int64)
    cubes = []
    for letter in range(nl):
        c = buddy.bddtrue
        for i, p in enumerate(props):
            if p in var:
                v = buddy.bdd_ithvar(var[p]) if letter >> i & 1 else buddy.bdd_nithvar(var[p])
                c = c & v
        cubes.append(c)
    for e in aut.edges():
        sets = list(e.acc.sets())
        colour = sets[0] if sets else 0
        for letter in range(nl):
            if (e.cond & cubes[letter]) != buddy.bddfalse:
                nxt[e.src, letter] = e.dst
                col[e.src, letter] = colour
    if (nxt < 0).any():  # pragma: no cover - complete automaton requested
        raise RuntimeError("parity automaton is not complete")
    return nq, aut.get_init_state_number(), nxt, col


def _attractor(player, target, nodes, owner, succ, pred):
    """Attractor of ``player`` to ``target`` inside ``nodes``; returns (set, strategy)."""
    attr = set(target)
    strat: dict[int, int] = {}
    count = {v: sum(1 for w in succ[v] if w in nodes) for v in nodes if owner[v] != player}
    queue = list(attr)
    while queue:
        w = queue.pop()
        for v in pred[w]:
            if v not in nodes or v in attr:
                continue
            if owner[v] == player:
                attr.add(v)
                strat[v] = w
                queue.append(v)
            else:
                count[v] -= 1
                if count[v] == 0:
                    attr.add(v)
                    queue.append(v)
    return attr, strat


def _zielonka(nodes, owner, prio, succ, pred):
    """Zielonka's algorithm (max parity, player 0 wins on even); returns
    ``(W0, W1, strategy0, strategy1)`` with positional strategies on the players' nodes."""
    if not nodes:
        return set(), set(), {}, {}
    d = max(prio[v] for v in nodes)
    p = d % 2
    top = {v for v in nodes if prio[v] == d}
    a, astrat = _attractor(p, top, nodes, owner, succ, pred)
    w = _zielonka(nodes - a, owner, prio, succ, pred)
    wp, wo = (w[0], w[1]) if p == 0 else (w[1], w[0])
    sp, so = (w[2], w[3]) if p == 0 else (w[3], w[2])
    if not wo:
        strat = dict(sp)
        strat.update(astrat)
        for v in top:
            if owner[v] == p and v not in strat:
                strat[v] = next(x for x in succ[v] if x in nodes)
        res_p, res_o, st_p, st_o = set(nodes), set(), strat, {}
    else:
        b, bstrat = _attractor(1 - p, wo, nodes, owner, succ, pred)
        w2 = _zielonka(nodes - b, owner, prio, succ, pred)
        w2p, w2o = (w2[0], w2[1]) if p == 0 else (w2[1], w2[0])
        s2p, s2o = (w2[2], w2[3]) if p == 0 else (w2[3], w2[2])
        st_o = dict(s2o)
        st_o.update(so)
        st_o.update(bstrat)
        res_p, res_o, st_p = w2p, w2o | b, dict(s2p)
    if p == 0:
        return res_p, res_o, st_p, st_o
    return res_o, res_p, st_o, st_p


def ltlsynt_knowledge(
    formula: str,
    ins: Sequence[str],
    outs: Sequence[str],
    timeout: float | None = None,
) -> SynthesisResult:
    """Decide LTL realizability (Mealy system: reads the inputs, then sets the outputs).

    Observations are input valuations (bitmask over ``ins``), actions output valuations
    (bitmask over ``outs``), letters ``ins | outs << len(ins)`` as in :mod:`synthesis.ltlsynt`.
    Route ``"breakpoint"``: the formula has a deterministic Buchi automaton; the Buchi game over
    (automaton state, last input, accepting flag) is solved with the knowledge engine's solver
    (full observation: the knowledge is a single state, no breakpoint set is needed beyond the
    flag). Route ``"parity"``: otherwise, Spot's deterministic parity automaton and Zielonka's
    algorithm. Both are exact (the games are determined), so unrealizability needs no separate
    dual search; the report gives the environment's winning region size.
    """
    from synthesis.automata import deterministic_buchi
    from synthesis.ltlsynt import check_partition

    t0 = time.perf_counter()
    ins, outs = list(ins), list(outs)
    check_partition(formula, ins, outs)
    props = ins + outs
    ni, no = 1 << len(ins), 1 << len(outs)
    shift = len(ins)
    dba = deterministic_buchi(formula, props)
    report: dict[str, object] = {"engine": "knowledge"}
    if dba is not None:
        nq = dba.n_states
        nxt = np.zeros((nq, 1 << len(props)), np.int64)
        acc = np.zeros_like(nxt, dtype=bool)
        for q in range(nq):
            for a in range(1 << len(props)):
                ((q2, mk),) = dba.edges[q][a]
                nxt[q, a], acc[q, a] = q2, mk
        # positions 1 + (q * ni + i) * 2 + a; position 0 = root; env nodes (q * ni + i) * no + o,
        # root env node last
        n_pos = 1 + nq * ni * 2
        n_env = nq * ni * no
        q_, i_, o_ = np.meshgrid(np.arange(nq), np.arange(ni), np.arange(no), indexing="ij")
        q_, i_, o_ = q_.ravel(), i_.ravel(), o_.ravel()
        letter = i_ | (o_ << shift)
        q2 = nxt[q_, letter]
        a2 = acc[q_, letter].astype(np.int64)
        succ = 1 + ((q2[:, None] * ni + np.arange(ni)[None, :]) * 2 + a2[:, None])
        root_succ = 1 + (dba.initial[0] * ni + np.arange(ni)) * 2
        env_succ = np.concatenate([succ.ravel(), root_succ])
        env_obs = np.concatenate([np.tile(np.arange(ni), n_env), np.arange(ni)])
        env_ptr = np.arange(n_env + 2, dtype=np.int64) * ni
        env_input = np.concatenate([o_, [-1]])
        pos_counts = np.full(n_pos, no, np.int64)
        pos_counts[0] = 1
        pos_ptr = np.concatenate(([0], np.cumsum(pos_counts)))
        qi = (np.arange(n_pos - 1) // 2)  # (q * ni + i) of each non-root position
        pos_env = np.concatenate(
            [[n_env], (qi[:, None] * no + np.arange(no)[None, :]).ravel()]
        )
        accp = np.zeros(n_pos, bool)
        accp[1:] = (np.arange(n_pos - 1) & 1) == 1
        win, choice, _ = solve_buchi_game(pos_ptr, pos_env, env_ptr, env_succ, accp)
        verdict = bool(win[0])
        report.update(route="breakpoint", automaton_states=nq, positions=n_pos - 1)
        report["environment_winning_positions"] = int((~win[1:]).sum())
        mealy = None
        if verdict:
            raw = _strategy_mealy(env_ptr, env_succ, env_obs, env_input, choice, n_env, ni)
            from synthesis.minimize import minimize_mealy

            mealy = minimize_mealy(raw)
            report["controller_states_raw"] = raw.n_states
    else:
        nq, q0, nxt, col = _parity_automaton(formula, props)
        n_col = int(col.max()) + 1
        # vertices: controller (q, i) (priority 0, neutral in max parity), environment
        # (q, i, o) with the colour of the transition q -(i, o)-> q', and an environment root
        owner: dict[int, int] = {}
        prio: dict[int, int] = {}
        succ_d: dict[int, list[int]] = {}

        def cid(q: int, i: int) -> int:
            return q * ni + i

        base = nq * ni

        def eid(q: int, i: int, o: int) -> int:
            return base + (q * ni + i) * no + o

        root = base + nq * ni * no
        for q in range(nq):
            for i in range(ni):
                for o in range(no):
                    v = eid(q, i, o)
                    letter = i | (o << shift)
                    owner[v], prio[v] = 1, int(col[q, letter])
                    q2 = int(nxt[q, letter])
                    succ_d[v] = [cid(q2, i2) for i2 in range(ni)]
                v = cid(q, i)
                owner[v], prio[v] = 0, 0
                succ_d[v] = [eid(q, i, o) for o in range(no)]
        owner[root], prio[root] = 1, 0
        succ_d[root] = [cid(q0, i) for i in range(ni)]
        pred: dict[int, list[int]] = {v: [] for v in owner}
        for v, ws in succ_d.items():
            for w in ws:
                pred[w].append(v)
        w0, w1, s0, _ = _zielonka(set(owner), owner, prio, succ_d, pred)
        verdict = root in w0
        report.update(
            route="parity: no deterministic Buchi automaton (Manna-Pnueli class above "
            "recurrence); Zielonka on Spot's deterministic parity automaton",
            automaton_states=nq,
            parity_colours=n_col,
            positions=len(owner),
            environment_winning_positions=len(w1),
        )
        mealy = None
        if verdict:
            # the Mealy memory is the env vertex (q, i, o) reached; on input i' the strategy
            # at ctrl vertex (q', i', c) picks an env vertex (q', i', o')
            zid = {root: 0}
            order = [root]
            rows_a, rows_n = [], []
            k = 0
            while k < len(order):
                v = order[k]
                k += 1
                ra = np.full(ni, -1, np.int64)
                rn = np.full(ni, -1, np.int64)
                for j, w in enumerate(succ_d[v]):
                    e2 = s0[w]
                    o2 = (e2 - base) % no
                    if e2 not in zid:
                        zid[e2] = len(order)
                        order.append(e2)
                    ra[j], rn[j] = o2, zid[e2]
                rows_a.append(ra)
                rows_n.append(rn)
            raw = MealyMachine(len(order), ni, 0, np.array(rows_a), np.array(rows_n))
            from synthesis.minimize import minimize_mealy

            mealy = minimize_mealy(raw)
            report["controller_states_raw"] = raw.n_states
    report["realizable"] = verdict
    report["controller_states"] = mealy.n_states if mealy is not None else 0
    report["seconds"] = round(time.perf_counter() - t0, 4)
    if timeout is not None and report["seconds"] > timeout:
        report["over_timeout"] = True
    return SynthesisResult(verdict, mealy, report)
