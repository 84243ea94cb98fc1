"""Strongly connected components, for adjacency lists and CSR graphs, by scipy.

``scipy.sparse.csgraph.connected_components(connection="strong")`` gives the same partition as
the Tarjan routines this module used to hold (a plain Python one and a numba one), at the same
speed on large graphs and about three times faster between 1,000 and 20,000 nodes
(``scripts/bench_scc.py``). Every caller only asks whether two nodes share a component.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components


def strongly_connected_components(n: int, adj: Sequence[Sequence[int]]) -> np.ndarray:
    """Component id (int64 array) of each of the ``n`` nodes; ``adj[v]`` are the successors of
    ``v``. Ids are ``0 .. k-1`` for ``k`` components, in no promised order."""
    lengths = np.fromiter((len(a) for a in adj), dtype=np.int64, count=n)
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(lengths, out=ptr[1:])
    idx = np.fromiter(itertools.chain.from_iterable(adj), dtype=np.int64, count=int(ptr[-1]))
    return scc_csr(ptr, idx)


def scc_csr(ptr: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``strongly_connected_components`` for a graph in CSR form: the successors of ``v`` are
    ``idx[ptr[v]:ptr[v + 1]]``."""
    ptr = np.ascontiguousarray(ptr, dtype=np.int64)
    idx = np.ascontiguousarray(idx, dtype=np.int64)
    n = len(ptr) - 1
    if n < 0:
        raise ValueError("CSR pointer array must not be empty")
    if len(idx) and (idx.min() < 0 or idx.max() >= n):
        raise ValueError(f"CSR successor index out of range 0..{n - 1}")
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    graph = csr_matrix((np.ones(len(idx), dtype=np.int8), idx, ptr), shape=(n, n))
    _, labels = connected_components(graph, directed=True, connection="strong")
    return labels.astype(np.int64)
