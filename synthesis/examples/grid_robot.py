"""Toy grid-robot systems for tests and benchmarks (the environments build the real abstractions).

:func:`grid_robot_system` builds a random tiled grid world as a :class:`FiniteSystem` directly,
without a continuous model: cells, optional headings, coloured tiles as observations and the
pick-up / drop-off / obstacle propositions of :data:`DEFAULT_TASK`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from synthesis.finite_system import FiniteSystem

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
