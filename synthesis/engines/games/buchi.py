"""A Buchi game solver on an explicit graph (compiled with numba).

Shared by the knowledge engine (the knowledge game and its full-observation pre-pass) and by
plain LTL synthesis (:mod:`synthesis.engines.ltlsynt.knowledge`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

INF = np.int64(1) << 60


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
    n_pos, pos_ptr, pos_env, env_ptr, env_succ, acc, forced_win, forced_lose, front_cost, above
):
    n_env = len(env_ptr) - 1
    own_ptr, own = _reverse(n_pos, pos_ptr, pos_env, n_env)
    rev_ptr, rev = _reverse(n_env, env_ptr, env_succ, n_pos)
    z = ~forced_lose & above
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
        # Z <- Z & F(Z): from any Z above the winning region this decreases to it (from all
        # positions, F(Z) <= Z anyway)
        same = True
        for p in range(n_pos):
            if z[p] and not in_y[p]:
                same = False
                z[p] = False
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
    above: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solve the Buchi game (controller wants ``acc`` positions infinitely often).

    Returns ``(win, choice, cost)``: the controller's winning region, a winning strategy (the
    environment node to move to, ``-1`` outside the region and at ``forced_win`` positions)
    and the strategy's worst-case cost of reaching the next accepting/forced-win position.

    ``above`` (bool over positions) is a set known to contain the winning region, such as the
    region of a game that gave the controller more (a warm start): the greatest fixpoint is
    then iterated from it instead of from every position, with the same result; a set that
    does not contain the winning region gives a wrong one.
    """
    n = len(acc)
    fw = np.zeros(n, bool) if forced_win is None else np.asarray(forced_win, bool)
    fl = np.zeros(n, bool) if forced_lose is None else np.asarray(forced_lose, bool)
    fc = np.zeros(n, np.int64) if front_cost is None else np.asarray(front_cost, np.int64)
    top = np.ones(n, bool) if above is None else np.asarray(above, bool)
    if len(top) != n:
        raise ValueError(f"above has {len(top)} entries for {n} positions")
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
        top,
    )
    return win, choice, cost
