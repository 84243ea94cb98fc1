"""The cost mode of :class:`abocd_gym.envs.tiles.TilesEnv` (``terminate_on_violation=False``):
what a violating step does instead of ending the episode.

The violating move is undone and the robot *bumps and turns*, as a floor robot does on a wall:
it is put back where it was and a unicycle turns to face the way it came, a half turn from the
heading it arrived with (kept on the heading lattice when ``heading_lattice`` is set; a bump
right after a bump leaves the heading as it is; a point robot has no heading and only stays
put). The monitor keeps its state (restarted from the current valuation if that state violated
too), since the position, and with it the valuation, is the one before the move.

Why the half turn: every unicycle input drives forward, so a robot that only stayed put while
facing a wall violated on every later step whatever it did (a uniformly random policy on
``ABoCD-Tiles-v0`` violated on 93% of its steps). After the half turn the last move can be
driven backwards: from heading ``th + pi`` the mirrored input (``forward`` for ``forward``,
``forward_right`` for ``forward_left`` and back) retraces the arc that led here, to the state
before it, which did not violate (up to one step's disturbance). So after every bump some
input leads on without a violation: under random play on ``ABoCD-Tiles-v0`` the violations fell
to 11% of the steps and every one of them had such an input; on ``ABoCD-PaperTiles-v0``, whose
arcs can end on the arena's edge, 5 of 870 had none, where the retraced move's disturbance
crosses the edge. A robot placed by ``reset`` has no last move: its half turn only faces it
away from what it hit.

The terminating mode (the default, every registered id and the synthesizer's model) never
reaches this code.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from abocd_gym.dynamics import wrap_angle
from abocd_gym.task import TaskMonitor

Array = np.ndarray

HALF_TURN = math.pi
"""The heading change of a bump (radians)."""


def bump_and_turn(
    prev_state: Array,
    heading_dims: Sequence[int],
    lattice: float | None = None,
    *,
    again: bool = False,
) -> Array:
    """The state after a violating move: ``prev_state`` with each heading (the periodic
    dimensions ``heading_dims``) turned by :data:`HALF_TURN`, rounded to multiples of
    ``lattice`` when it is given, and wrapped into ``[-pi, pi)``.

    ``again``: the step before was a bump too, so the robot already faces the way it came and
    keeps its heading (turning back would face it into the obstacle once more).
    """
    state = np.array(prev_state, dtype=float)
    for d in () if again else heading_dims:
        th = float(state[d]) + HALF_TURN
        if lattice is not None:
            th = float(np.round(th / lattice) * lattice)
        state[d] = wrap_angle(th)
    return state


def monitor_after_bump(task: TaskMonitor, prev_q: int, state: Array) -> int:
    """The monitor state after a bump: ``prev_q``, or the start from ``state``'s valuation
    when ``prev_q`` is itself violating (the valuation does not change with the heading)."""
    if not task.monitor.violating[prev_q]:
        return prev_q
    return task.start(state).state
