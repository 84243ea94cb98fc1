"""The compiled expansion of a knowledge-game position: successor keys per input and observation.

Semantics: :mod:`synthesis.engines.knowledge`; hulls: :mod:`synthesis.engines.knowledge.hull`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from synthesis.engines.knowledge.hull import hull_pairs


@njit(cache=True)
def _grow(data, w, need):
    """``data`` (its first ``w`` items) in an array with room for ``need`` more."""
    if w + need <= len(data):
        return data
    new = np.empty(max(2 * len(data), w + need), data.dtype)
    new[:w] = data[:w]
    return new


@njit(cache=True)
def successor_keys(
    k_arr,
    o_arr,
    inputs,
    n_in,
    nq,
    ptr,
    codes,
    obs,
    obs_ptr,
    obs_idx,
    ymark,
    mark,
    omark,
    srcmark,
    use_hull,
    coords,
    box_strides,
    box_shape,
    snap,
    offset,
    group,
    n_groups,
    win,
    hmark,
    hbuf,
    obuf,
):
    """Successors of ``(K, O)`` under each input in ``inputs`` and each observation.

    Returns ``(rec_u, rec_y, rec_start, data)``: record ``r`` is input ``rec_u[r]``,
    observation ``rec_y[r]`` and the key ``data[rec_start[r]:rec_start[r+1]]`` =
    ``[|K'|, K'..., O'...]`` (both sorted). With ``use_hull`` both sets are replaced by their
    hulls (:mod:`synthesis.engines.knowledge.hull`).
    """
    n_obs = obs.shape[1]
    n = obs.shape[0]
    src = o_arr if len(o_arr) > 0 else k_arr
    for e in src:
        srcmark[e] = True
    bound = 0
    for u in inputs:
        for e in k_arr:
            bound += ptr[e * n_in + u + 1] - ptr[e * n_in + u]
    kp = np.empty(bound + 1, np.int64)
    op = np.empty(bound + 1, np.int64)
    kf = np.empty(bound + 1, np.int64)
    of = np.empty(bound + 1, np.int64)
    data = np.empty(2 * bound + 8 * len(inputs) + 1, np.int32)
    ys = np.empty(n_obs, np.int64)
    no_within = np.zeros(0, np.bool_)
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
        # the observations some successor cell may emit, ascending
        n_y = 0
        for i in range(nk):
            x = ks[i] // nq
            for j in range(obs_ptr[x], obs_ptr[x + 1]):
                y = obs_idx[j]
                if not ymark[y]:
                    ymark[y] = True
                    ys[n_y] = y
                    n_y += 1
        y_sorted = np.sort(ys[:n_y])
        for i in range(n_y):
            ymark[y_sorted[i]] = False
        for y in y_sorted:
            cnt = 0
            for i in range(nk):
                if obs[ks[i] // nq, y]:
                    kf[cnt] = ks[i]
                    cnt += 1
            if cnt == 0:
                continue
            ocnt = 0
            for i in range(no):
                if obs[os_[i] // nq, y]:
                    of[ocnt] = os_[i]
                    ocnt += 1
            if use_hull:
                hk = hull_pairs(
                    kf[:cnt],
                    n,
                    nq,
                    y,
                    coords,
                    box_strides,
                    box_shape,
                    snap,
                    offset,
                    group,
                    n_groups,
                    win,
                    obs,
                    no_within,
                    hbuf,
                )
                ho = 0
                if ocnt > 0:
                    for i in range(hk):
                        hmark[hbuf[i]] = True
                    ho = hull_pairs(
                        of[:ocnt],
                        n,
                        nq,
                        y,
                        coords,
                        box_strides,
                        box_shape,
                        snap,
                        offset,
                        group,
                        n_groups,
                        win,
                        obs,
                        hmark,
                        obuf,
                    )
                    for i in range(hk):
                        hmark[hbuf[i]] = False
                kk, k_len, oo, o_len = hbuf, hk, obuf, ho
            else:
                kk, k_len, oo, o_len = kf, cnt, of, ocnt
            data = _grow(data, w, 1 + k_len + o_len)
            start = w
            data[w] = k_len
            w += 1
            for i in range(k_len):
                data[w] = kk[i]
                w += 1
            for i in range(o_len):
                data[w] = oo[i]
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
def successor_batch(ps, arena, start, losing_min, safe, tail):
    """:func:`successor_keys` for the positions ``ps`` at once, reading ``(K, O)`` from the
    store's ``arena``; ``tail`` holds :func:`successor_keys`'s arguments after its inputs.

    Returns ``(status, n_allowed, allowed, rec_node, rec_y, rec_start, data)``. ``status[i]``
    is 0 (expanded), 1 (dead: a pair of ``K`` loses with full view) or 2 (``K`` holds the
    least pair of a knowledge proved losing: left to the caller's antichain check). Position
    ``i``'s allowed inputs are the next ``n_allowed[i]`` of ``allowed`` (its environment
    nodes, numbered across the batch); record ``r`` belongs to node ``rec_node[r]``, with
    observation ``rec_y[r]`` and key ``data[rec_start[r]:rec_start[r+1]]``.
    """
    n_in = tail[0]
    win = tail[-4]
    m = len(ps)
    status = np.zeros(m, np.int64)
    n_allowed = np.zeros(m, np.int64)
    allowed = np.empty(16 + m * n_in, np.int64)
    n_al = 0
    rec_node = np.empty(1024, np.int64)
    rec_y = np.empty(1024, np.int64)
    rec_start = np.empty(1025, np.int64)
    data = np.empty(1 << 16, np.int32)
    n_rec = 0
    w = 0
    inputs = np.empty(n_in, np.int64)
    for i in range(m):
        p = ps[i]
        a = start[p]
        nk = arena[a]
        k_arr = arena[a + 1 : a + 1 + nk].astype(np.int64)
        o_arr = arena[a + 1 + nk : start[p + 1]].astype(np.int64)
        dead = False
        hit = False
        for e in k_arr:
            if not win[e]:
                dead = True
                break
            if losing_min[e]:
                hit = True
        if dead:
            status[i] = 1
            continue
        if hit:
            status[i] = 2
            continue
        n_u = 0
        for u in range(n_in):
            ok = True
            for e in k_arr:
                if not safe[e, u]:
                    ok = False
                    break
            if ok:
                inputs[n_u] = u
                n_u += 1
        n_allowed[i] = n_u
        if n_u == 0:
            continue
        node0 = n_al
        for j in range(n_u):
            allowed[n_al + j] = inputs[j]
        n_al += n_u
        ru, ry, rs, d = successor_keys(k_arr, o_arr, inputs[:n_u], *tail)
        k = len(ru)
        rec_node = _grow(rec_node, n_rec, k)
        rec_y = _grow(rec_y, n_rec, k)
        rec_start = _grow(rec_start, n_rec + 1, k + 1)
        data = _grow(data, w, len(d))
        j = 0
        for r in range(k):
            while inputs[j] != ru[r]:
                j += 1
            rec_node[n_rec + r] = node0 + j
            rec_y[n_rec + r] = ry[r]
            rec_start[n_rec + r] = w + rs[r]
        n_rec += k
        data[w : w + len(d)] = d
        w += len(d)
    rec_start[n_rec] = w
    return (
        status,
        n_allowed,
        allowed[:n_al],
        rec_node[:n_rec],
        rec_y[:n_rec],
        rec_start[: n_rec + 1],
        data[:w],
    )
