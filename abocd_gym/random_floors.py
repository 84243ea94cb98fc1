"""Seeded random floors: a benchmark of layouts that nobody tuned the engine to (issue 24).

:func:`random_floor` draws one floor from a seed; :func:`floor_text` writes it in the layout
TOML format (:mod:`abocd_gym.layout`), so ``gym.make("ABoCD-Tiles-v0", layout=path)`` and
``abocd synthesize ABoCD-Tiles-v0 --layout path`` take it as they take a user's own floor. The
command is ``abocd random-floor SEED`` and the benchmark ``scripts/bench_random_floors.py``.

Every floor is 6 m x 6 m with 0.5 m tiles (4 x 4 cells at eta = 0.125 m: 9,216 cells with the
quarter-turn heading) and the quarter-turn unicycle and task of ``ABoCD-Tiles-v0``
(``G !obstacle & G F pickup & G F dropoff``). What the seed draws, all from one
``numpy.random.default_rng(seed)``:

- the colouring, one of :data:`KINDS`:

  - ``random``: every tile an independent uniform draw from plain and four colours;
  - ``periodic3`` / ``periodic4`` (``_plain``: plain floor is one of the colours): colour
    ``(a i + b j + c) mod p`` of tile ``(i, j)`` (``a``, ``b`` prime to ``p``), so the floor
    repeats every ``p`` tiles in both directions and looks the same from many places (aliasing);
  - ``patches``: a Voronoi partition of the tiles around 4-8 random centres, one colour per
    patch (large areas of one colour: a robot inside one learns nothing);
  - ``lookalike``: the east half a copy of the west half, with zero or one tile changed;

- the tile and arena edges on the abstraction grid (cell edges at ``0.0625 + 0.125 k``) or off
  it (a random origin between cell edges, so cells meet two tiles: ``H^`` non-deterministic);
- the pillar (``obstacle``), 1-1.6 m square, at least 0.5 m from the walls; pick-up and
  drop-off boxes of 0.8-1.8 m sides, apart from the pillar and each other; their edges on
  multiples of 0.1 m (never a cell edge: they cut cells) or on cell edges;
- the start: one cell's centre, at least 0.3 m from the walls and every region, and one of the
  four quarter-turn headings.

Nothing is rejected for being hard: a drawn floor may be unrealizable (the look-alike halves
often are), and the benchmark reports every seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from abocd_gym.paper_layouts import ETA, ON_GRID, PALETTE, ROBOT

KINDS = (
    "random",
    "periodic3",
    "periodic3_plain",
    "periodic4",
    "periodic4_plain",
    "patches",
    "lookalike",
)
"""The colouring kinds a seed draws from, uniformly."""

COLOURS = ("plain", "red", "green", "blue", "yellow")
SYMBOLS = ".RGBY"
SIZE = 6.0
"""The arena's side (m)."""
TILE = 0.5
"""The tiles' side (m)."""

Box2 = tuple[tuple[float, float], tuple[float, float]]


@dataclass(frozen=True)
class RandomFloor:
    """One drawn floor: the seed, what was drawn, and the layout's contents.

    ``rows``: tile symbols (``SYMBOLS``), top row first; ``origin``: the arena's and the tile
    grid's lower-left corner (both coordinates); boxes are ``(lo, hi)`` in metres.
    """

    seed: int
    kind: str
    on_grid: bool
    regions_on_grid: bool
    origin: float
    rows: tuple[str, ...]
    pillar: Box2
    pickup: Box2
    dropoff: Box2
    start: tuple[float, float]
    heading: float

    @property
    def name(self) -> str:
        return f"random{self.seed:04d}"

    @property
    def description(self) -> str:
        grid = "on" if self.on_grid else "off"
        regs = "on" if self.regions_on_grid else "off"
        return (
            f"seeded random floor {self.seed}: {self.kind} colouring, tile edges {grid} the "
            f"grid, region edges {regs} it"
        )


def _colouring(kind: str, n: int, rng: np.random.Generator) -> np.ndarray:
    """Colour indices into :data:`COLOURS` of an ``n x n`` tile grid (``[j, i]``: row ``j``
    from the bottom, column ``i``)."""
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    if kind == "random":
        return rng.integers(0, len(COLOURS), size=(n, n))
    if kind.startswith("periodic"):
        p = int(kind[len("periodic")])
        pool = list(range(len(COLOURS))) if kind.endswith("_plain") else list(range(1, 5))
        palette = rng.choice(pool, size=p, replace=False)
        if kind.endswith("_plain") and 0 not in palette:
            palette[0] = 0
        units = [v for v in range(1, p) if math.gcd(v, p) == 1]  # so the period is p, not less
        a, b = (int(v) for v in rng.choice(units, size=2))
        c = int(rng.integers(0, p))
        return palette[(a * i + b * j + c) % p]
    if kind == "patches":
        k = int(rng.integers(4, 9))
        centres = rng.uniform(0, n, size=(k, 2))
        d = (i[..., None] + 0.5 - centres[:, 0]) ** 2 + (j[..., None] + 0.5 - centres[:, 1]) ** 2
        return rng.integers(0, len(COLOURS), size=k)[d.argmin(axis=2)]
    if kind == "lookalike":
        half = n // 2
        west = rng.integers(0, len(COLOURS), size=(n, half))
        out = np.concatenate([west, west], axis=1)
        if rng.random() < 0.5:  # one tile changed in the east half
            r, c = int(rng.integers(0, n)), int(rng.integers(half, n))
            out[r, c] = (out[r, c] + int(rng.integers(1, len(COLOURS)))) % len(COLOURS)
        return out
    raise ValueError(f"unknown colouring kind {kind!r}; known: {', '.join(KINDS)}")


def _edge(v: float, on_grid: bool) -> float:
    """``v`` rounded to a cell edge (``0.0625 + 0.125 k``) or to a multiple of 0.1 m."""
    if on_grid:
        return round(ON_GRID + ETA * round((v - ON_GRID) / ETA), 6)
    return round(round(v * 10) / 10, 1)


def _apart(a: Box2, b: Box2, gap: float) -> bool:
    """Are boxes ``a`` and ``b`` at least ``gap`` apart along some axis?"""
    return any(a[0][d] >= b[1][d] + gap or b[0][d] >= a[1][d] + gap for d in (0, 1))


def _box(
    rng: np.random.Generator, lo: float, hi: float, sides: tuple[float, float], on_grid: bool
) -> Box2:
    """A box of random sides in ``sides`` inside ``[lo, hi]^2``, edges rounded."""
    w, h = rng.uniform(*sides, size=2)
    x, y = rng.uniform(lo, hi - w), rng.uniform(lo, hi - h)
    bl = (_edge(x, on_grid), _edge(y, on_grid))
    return bl, (_edge(x + w, on_grid), _edge(y + h, on_grid))


def random_floor(seed: int) -> RandomFloor:
    """The floor of ``seed`` (any non-negative integer; the same seed, the same floor)."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng([24, int(seed)])
    kind = KINDS[int(rng.integers(0, len(KINDS)))]
    on_grid = bool(rng.random() < 0.5)
    regions_on_grid = bool(rng.random() < 0.3)
    # off the grid: an origin strictly between two cell edges, at least 0.01 m from both
    origin = ON_GRID if on_grid else round(float(rng.uniform(ON_GRID + 0.01, 0.1775)), 3)
    n = round(SIZE / TILE)
    colours = _colouring(kind, n, rng)
    rows = tuple("".join(SYMBOLS[c] for c in colours[j]) for j in reversed(range(n)))
    lo, hi = origin, origin + SIZE
    for _ in range(10_000):
        pillar = _box(rng, lo + 0.5, hi - 0.5, (1.0, 1.6), regions_on_grid)
        pickup = _box(rng, lo + 0.2, hi - 0.2, (0.8, 1.8), regions_on_grid)
        dropoff = _box(rng, lo + 0.2, hi - 0.2, (0.8, 1.8), regions_on_grid)
        boxes = (pillar, pickup, dropoff)
        if not all(
            b[0][d] < b[1][d] and lo < b[0][d] and b[1][d] < hi for b in boxes for d in (0, 1)
        ):
            continue
        if not (
            _apart(pillar, pickup, 0.4)
            and _apart(pillar, dropoff, 0.4)
            and _apart(pickup, dropoff, 0.4)
        ):
            continue
        # the start: a cell centre (0.125 k) away from the walls and every region
        k = rng.integers(math.ceil((lo + 0.3) / ETA), math.floor((hi - 0.3) / ETA) + 1, size=2)
        sx, sy = (float(v) * ETA for v in k)
        here: Box2 = ((sx - 0.3, sy - 0.3), (sx + 0.3, sy + 0.3))
        if all(_apart(here, b, 0.0) for b in boxes):
            break
    else:  # pragma: no cover - the draw above succeeds within a few tries
        raise RuntimeError(f"seed {seed}: no placement of the regions found")
    heading = (0.0, math.pi / 2, -math.pi / 2, math.pi)[int(rng.integers(0, 4))]
    return RandomFloor(
        int(seed),
        kind,
        on_grid,
        regions_on_grid,
        origin,
        rows,
        pillar,
        pickup,
        dropoff,
        (sx, sy),
        heading,
    )


def _region(name: str, prop: str, box: Box2) -> str:
    (x0, y0), (x1, y1) = box
    return (
        f'[[region]]\nname = "{name}"\nproposition = "{prop}"\n'
        f"lo = [{x0!r}, {y0!r}]\nhi = [{x1!r}, {y1!r}]\n"
    )


def floor_text(floor: RandomFloor) -> str:
    """The TOML layout file of ``floor``."""
    o = floor.origin
    hi = round(o + SIZE, 6)
    legend = ", ".join(f'"{s}" = "{c}"' for s, c in zip(SYMBOLS, COLOURS, strict=True))
    sx, sy = floor.start
    h = floor.heading
    body = [
        f"# Seeded random floor (issue 24), written by abocd random-floor {floor.seed}.\n"
        f'name = "{floor.name}"\ndescription = "{floor.description}"\n'
        f"colours = {list(COLOURS)!r}\n".replace("'", '"'),
        f"[arena]\nlo = [{o!r}, {o!r}]\nhi = [{hi!r}, {hi!r}]\n",
        PALETTE,
        f"[tiles]\norigin = [{o!r}, {o!r}]\nsize = [{TILE!r}, {TILE!r}]\n"
        f"legend = {{ {legend} }}\nrows = [\n" + "".join(f'  "{r}",\n' for r in floor.rows) + "]\n",
        _region("pillar", "obstacle", floor.pillar),
        _region("pickup", "pickup", floor.pickup),
        _region("dropoff", "dropoff", floor.dropoff),
        f"[start]\nlo = [{round(sx - 0.025, 6)!r}, {round(sy - 0.025, 6)!r}]\n"
        f"hi = [{round(sx + 0.025, 6)!r}, {round(sy + 0.025, 6)!r}]\nheading = [{h!r}, {h!r}]\n",
        ROBOT.format(episode_length=int(75 * SIZE + 100)),
    ]
    return "\n".join(body)
