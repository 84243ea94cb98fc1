"""The product ``S^ x D`` of the knowledge engine: successor codes and full-observation winners."""

from __future__ import annotations

import numpy as np
from numba import njit

from synthesis.engines.games.buchi import solve_buchi_game
from synthesis.engines.knowledge.tables import TableAutomaton
from synthesis.finite_system import FiniteSystem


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


class KnowledgeProduct:
    """``S^ x D`` with product successor tables and the full-observation winning pairs."""

    def __init__(self, system: FiniteSystem, dba: TableAutomaton) -> None:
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
        # H^ as CSR: the observations cell x may emit are obs_idx[obs_ptr[x]:obs_ptr[x + 1]]
        rows, cols = np.nonzero(self.obs)
        self.obs_ptr = np.concatenate(([0], np.cumsum(np.bincount(rows, minlength=n)))).astype(
            np.int64
        )
        self.obs_idx = cols.astype(np.int64)
        self.win_pair, self.distance = self._full_observation()
        self.safe = _safe_inputs(n * nq, m, self.ptr, self.codes, self.win_pair)

    def _full_observation(self) -> tuple[np.ndarray, np.ndarray]:
        """Pairs winning the perfect-information game (positions ``2 * pair + accepting``), and
        per pair the worst-case number of steps to the next accepting transition under the
        optimal full-observation strategy (a lower bound for every partially observed
        controller; large for losing pairs)."""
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
        win, _, cost = solve_buchi_game(pos_ptr, pos_env, env_ptr, self.codes, acc)
        win_pair = win[0::2] & win[1::2]
        dist = np.where(win_pair, np.minimum(cost[0::2], 1 << 20), 1 << 20).astype(np.int64)
        return win_pair, dist
