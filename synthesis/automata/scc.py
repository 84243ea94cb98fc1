"""Strongly connected components (Tarjan), for adjacency lists and CSR graphs.

Large CSR graphs go through a compiled (numba) routine, small ones through plain Python.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np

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
