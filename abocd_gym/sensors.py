"""The two sensors of the paper: the tile colour under the robot (Fig. 1) and a noisy position
(Fig. 2). Both work on the position coordinates (the first two state dimensions)."""

from __future__ import annotations

import math

import numpy as np

from synthesis.abstraction.maps import tile_reading
from synthesis.problem import NoisyPositionSensor, TileSensor

Array = np.ndarray


def tile_colour(sensor: TileSensor, positions: Array) -> Array:
    """Colour index (0 = plain) of the tile under each position, (N,) int64.

    A position reads the tile whose half-open box ``[lo, hi)`` contains it, so on the edge
    shared by two tiles it reads the tile above / to the right: the cell the position rounds to
    in the abstraction grid (``UniformGrid.points_to_indices``), which makes the abstraction's
    ``"interior"`` observation map exact. On the top / right face of ``sensor.bounds`` (the
    arena) it reads the tile just inside; a position on no tile reads 0. This is
    :func:`synthesis.abstraction.maps.tile_reading`, the function the abstraction is checked
    against; every reading is one of the closed-tile readings of the set-valued sensor.
    """
    return tile_reading(sensor, positions)


def colour_at(sensor: TileSensor, position: Array) -> int:
    """Colour index of the tile under one position (see :func:`tile_colour`)."""
    return int(tile_colour(sensor, np.asarray(position, dtype=float)[None, :2])[0])


class TileLookup:
    """Fast colour lookup for single positions (the same answers as :func:`tile_colour`)."""

    def __init__(self, sensor: TileSensor) -> None:
        self.sensor = sensor
        n = len(sensor.tiles)
        self.lo = np.array([b.lo[:2] for b, _ in sensor.tiles], dtype=float).reshape(n, 2)
        self.hi = np.array([b.hi[:2] for b, _ in sensor.tiles], dtype=float).reshape(n, 2)
        self.colour = np.array([c for _, c in sensor.tiles], dtype=np.int64)
        b = sensor.bounds
        self.top = None if b is None else (float(b.hi[0]), float(b.hi[1]))

    def __call__(self, position: Array) -> int:
        if not len(self.colour):
            return 0
        x, y = float(position[0]), float(position[1])
        if self.top is not None:  # the arena's top / right face reads the tile just inside
            if x == self.top[0]:
                x = math.nextafter(x, -math.inf)
            if y == self.top[1]:
                y = math.nextafter(y, -math.inf)
        lo, hi = self.lo, self.hi
        hit = (lo[:, 0] <= x) & (lo[:, 1] <= y) & (x < hi[:, 0]) & (y < hi[:, 1])
        k = int(np.argmax(hit))
        return int(self.colour[k]) if hit[k] else 0


def measure_position(
    sensor: NoisyPositionSensor, position: Array, rng: np.random.Generator
) -> Array:
    """The measured position ``p + e`` with ``e`` uniform in ``[-epsilon, epsilon]`` per coordinate.

    Always draws exactly two numbers from ``rng`` (keeps random streams aligned across policies).
    """
    p = np.asarray(position, dtype=float)[:2]
    noise = rng.uniform(-sensor.epsilon, sensor.epsilon, size=2)
    return p + noise


def measurement_cell(sensor: NoisyPositionSensor, measurement: Array) -> Array:
    """Per-coordinate index of the measurement-grid cell of ``measurement`` (cells of width
    ``eta`` centred at integer multiples of ``eta``, as
    :class:`synthesis.abstraction.grid.UniformGrid`)."""
    m = np.atleast_2d(np.asarray(measurement, dtype=float))
    eta = np.asarray(sensor.eta)
    return np.floor(m / eta + 0.5).astype(np.int64)


class CompassSensor:
    """A coarse compass: the heading's sector out of ``sectors`` equal ones (issue 13, item 4).

    Sector ``s`` is the half-open arc ``[offset + s w, offset + (s + 1) w)`` with
    ``w = 2 pi / sectors`` (the heading taken modulo ``2 pi``). With the colour sensor it makes the
    observation ``(colour, sector)``; :func:`abocd_gym.compass.with_compass` builds that product
    observation map on an abstraction.
    """

    def __init__(self, sectors: int, offset: float = 0.0) -> None:
        if int(sectors) != sectors or sectors < 1:
            raise ValueError(f"compass sectors must be a positive whole number, got {sectors}")
        if not math.isfinite(offset):
            raise ValueError(f"compass offset must be finite, got {offset}")
        self.sectors = int(sectors)
        self.offset = float(offset)
        self.width = 2 * math.pi / self.sectors

    def read(self, theta: Array | float) -> Array:
        """Sector index of each heading (int64)."""
        t = np.mod(np.asarray(theta, dtype=float) - self.offset, 2 * math.pi)
        return np.minimum((t // self.width).astype(np.int64), self.sectors - 1)

    def meeting(self, lo: Array, hi: Array, *, closed: bool = False) -> Array:
        """Bool ``(N, sectors)``: the sectors that heading intervals ``[lo, hi)`` (``closed``:
        ``[lo, hi]``) meet; intervals are at most ``2 pi`` long. An interval end within 1e-9
        sector widths of a sector edge counts as on it (so heading cells whose edges are sector
        edges up to rounding read one sector); the float sliver this leaves out is what a
        compass in an environment would have to read the way the grid rounds."""
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        out = np.zeros((len(lo), self.sectors), dtype=bool)
        a = (lo - self.offset) / self.width
        b = (hi - self.offset) / self.width
        first = np.floor(a + 1e-9).astype(np.int64)
        # last sector touched: the one containing hi (closed) or just below hi (half-open)
        if closed:
            last = np.floor(b + 1e-9).astype(np.int64)
        else:
            last = np.ceil(b - 1e-9).astype(np.int64) - 1
        span = np.maximum(last - first, 0)
        for k in range(int(span.max(initial=0)) + 1):
            rows = np.flatnonzero(span >= k)
            out[rows, (first[rows] + k) % self.sectors] = True
        return out
