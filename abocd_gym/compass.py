"""The colour sensor with a coarse compass: observation ``(colour, heading sector)``.

:func:`with_compass` turns the abstraction of a colour-sensing unicycle (a
:class:`synthesis.finite_system.FiniteSystem` over a grid whose third dimension is the heading)
into the one of the same robot that also reads :class:`abocd_gym.sensors.CompassSensor`: the
observation map becomes the product ``H^(x) = colours(x) x sectors(x)``, where ``sectors(x)``
are the sectors the cell's heading interval meets. Transitions and predicates are unchanged.
Used by ``scripts/bench_heading.py`` (issue 13, item 4).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from abocd_gym.sensors import CompassSensor
from synthesis.abstraction.grid import UniformGrid
from synthesis.finite_system import FiniteSystem


def with_compass(
    system: FiniteSystem, grid: UniformGrid, compass: CompassSensor, *, closed: bool = False
) -> FiniteSystem:
    """``system`` with observation ``colour * compass.sectors + sector``.

    ``grid``: the abstraction's grid (its cell ``i`` is state ``i``; dimension 2 the heading).
    ``closed``: a cell may read the sectors its closed heading interval touches (a compass that
    reads either side on a sector edge); default: half-open cells, as the sensor reads.
    """
    if grid.dim < 3 or grid.size != system.n_states:
        raise ValueError(
            f"with_compass needs the system's own 3-dimensional grid (x, y, heading); got a "
            f"{grid.dim}-dimensional grid of {grid.size} cells for {system.n_states} states"
        )
    lo, hi = grid.cell_bounds(np.arange(grid.size))
    sec = compass.meeting(lo[:, 2], hi[:, 2], closed=closed)
    if not sec.any(axis=1).all():
        raise ValueError("a heading cell meets no compass sector")
    col = np.asarray(system.observations, dtype=bool)
    obs = (col[:, :, None] & sec[:, None, :]).reshape(system.n_states, -1)
    names = system.observation_names or tuple(str(c) for c in range(col.shape[1]))
    obs_names = tuple(f"{c}/{s}" for c in names for s in range(compass.sectors))
    meta = dict(system.meta)
    meta["compass"] = {"sectors": compass.sectors, "offset": compass.offset, "closed": closed}
    meta["ambiguous_cells"] = int((obs.sum(axis=1) > 1).sum())
    out = replace(system, observations=obs, observation_names=obs_names, meta=meta)
    out.validate()
    return out
