"""The certificate's information as an observation: the knowledge set of (cell, task state) pairs.

The certified controller of Schmuck and Zareian acts on what the abstraction says is possible
after the readings so far: its memory tracks, in effect, the pairs ``(x^, q)`` of an abstract
cell and a state of the task's automaton that are consistent with the observations, the inputs
and the model. :class:`KnowledgeTracker` tracks exactly that set online, from the sensor
readings and the abstraction alone (never the true state):

- at ``reset(o)``: the initial cells ``X^_0`` that may produce ``o``, each with the monitor states
  its possible valuations lead to from the monitor's initial state;
- at ``step(u, o)``: every successor ``x'`` in ``F^(x^, u)`` that may produce ``o``, with the
  states ``delta(q, l)`` for every ``q`` of a predecessor pair and every valuation ``l`` that
  ``x'`` may produce (the predicate map is non-deterministic where a cell straddles a region's
  edge).

A violation ends the episode (the registered environments' default), so a run that goes on
is in no violating monitor state: those pairs are dropped, which also drops the cells that
surely lie outside the arena. The abstraction over-approximates the robot (Thm. 2), so the true
cell and the true monitor state always lie in the tracked set; ``tests/test_belief.py`` checks
this along sampled runs.

:class:`BeliefObservation` gives a learner that set in a fixed-size form: a summary in the
full-state observation's form (mean position and heading of the possible cells, the share of
them in each monitor state, their spread and the set's size), then a binary occupancy map over
(monitor state, heading cell, coarse position bin), the position grid coarsened by an integer
factor to at most :data:`MAX_BINS` bins per axis. It uses the same
model the certified controller and the shield use, and no privileged input: the ``belief``
PPO variant answers whether a learner given the certificate's information learns the task.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from synthesis.finite_system import FiniteSystem

Array = np.ndarray

MAX_BINS = 16
"""Most position bins per axis of the belief map (a 32 x 32 grid is coarsened by 2)."""


class BeliefError(ValueError):
    """A reading the abstraction rules out (never expected of a sound abstraction)."""


def _letter_masks(system: FiniteSystem, letter_of_bits: Array) -> Array:
    """Per state, the bitmask over monitor letters of the valuations it may produce
    (:meth:`FiniteSystem.valuations`, each mapped to its letter by ``letter_of_bits``)."""
    out = np.zeros(system.n_states, dtype=np.int64)
    for x in range(system.n_states):
        for v in system.valuations(x):
            out[x] |= np.int64(1) << int(letter_of_bits[v])
    return out


class KnowledgeTracker:
    """The set of (abstract state, monitor state) pairs consistent with the run so far.

    ``monitor`` is the task's reward machine (:class:`synthesis.automata.monitor.Monitor`, at
    most 62 states); its propositions are matched to the system's by name.
    """

    def __init__(self, system: FiniteSystem, monitor: Any) -> None:
        if monitor.n_states > 62:
            raise ValueError(f"the belief tracks at most 62 monitor states, not {monitor.n_states}")
        missing = set(monitor.propositions) - set(system.propositions)
        if missing:
            raise ValueError(f"the abstraction has no predicate for {sorted(missing)}")
        self.system = system
        self.monitor = monitor
        n_props = len(system.propositions)
        letter_of_bits = np.zeros(1 << n_props, dtype=np.int64)
        for v in range(1 << n_props):
            true = [p for i, p in enumerate(system.propositions) if v >> i & 1]
            letter_of_bits[v] = monitor.letter([p for p in true if p in monitor.propositions])
        masks = _letter_masks(system, letter_of_bits)
        classes, self._cls = np.unique(masks, return_inverse=True)
        nq = monitor.n_states
        # _next[c, q]: bitmask of the monitor states reached from q on some letter of class c
        self._next = np.zeros((len(classes), nq), dtype=np.int64)
        for c, m in enumerate(classes.tolist()):
            for letter in range(monitor.n_letters):
                if m >> letter & 1:
                    self._next[c] |= np.int64(1) << monitor.next_state[:, letter]
        self._start = self._next[:, monitor.initial]
        self.cells = np.zeros(0, dtype=np.int64)
        self.qmask = np.zeros(0, dtype=np.int64)
        self.lost = 0
        """Steps of this episode whose input was disabled in a possible cell."""

    @property
    def n_pairs(self) -> int:
        """How many (cell, monitor state) pairs the set holds."""
        return int(sum(bin(int(m)).count("1") for m in self.qmask))

    def contains(self, cell: int, q: int) -> bool:
        """Is ``(cell, q)`` in the tracked set?"""
        hit = np.flatnonzero(self.cells == cell)
        return bool(hit.size) and bool(self.qmask[hit[0]] >> q & 1)

    def reset(self, observation: int) -> None:
        """Start from the initial cells that may produce ``observation``."""
        s = self.system
        cells = np.asarray(s.initial, dtype=np.int64)
        cells = cells[s.observations[cells, int(observation)]]
        if cells.size == 0:
            raise BeliefError(f"first observation {observation} is impossible in the abstraction")
        self.cells = np.unique(cells)
        self.qmask = self._start[self._cls[self.cells]]
        self.lost = 0

    def step(self, action: int, observation: int) -> None:
        """Advance by input ``action`` and the reading ``observation`` that followed it.

        Where ``action`` is disabled in a possible cell (the abstraction does not model a move
        that may leave its domain) and the run went on, the successor is unknown: the set falls
        back to every cell that may show ``observation`` (``lost`` counts these steps; on the
        enlarged grid of :func:`tracking_problem` it does not happen).
        """
        s = self.system
        pairs = self.cells * s.n_inputs + int(action)
        lo, hi = s.succ_ptr[pairs], s.succ_ptr[pairs + 1]
        counts = hi - lo
        if np.any(counts == 0):
            self._relocalise(int(observation))
            return
        src = np.repeat(np.arange(self.cells.size), counts)
        offs = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
        succ = s.succ_idx[np.repeat(lo, counts) + offs].astype(np.int64)
        keep = s.observations[succ, int(observation)]
        succ, src = succ[keep], src[keep]
        if succ.size == 0:
            raise BeliefError(
                f"observation {observation} after input {action} is impossible in the "
                "abstraction: it does not cover this run"
            )
        cls = self._cls[succ]
        new = np.zeros(succ.size, dtype=np.int64)
        masks = self.qmask[src]
        for q in range(self.monitor.n_states):
            on = (masks >> q & 1).astype(bool)
            new[on] |= self._next[cls[on], q]
        cells, inv = np.unique(succ, return_inverse=True)
        qmask = np.zeros(cells.size, dtype=np.int64)
        np.bitwise_or.at(qmask, inv, new)
        self.cells, self.qmask = cells, qmask

    def keep_states(self, allowed: int) -> None:
        """Drop the pairs whose monitor state is not in the bitmask ``allowed`` (and the cells
        left without one): what a run that went on rules out."""
        qmask = self.qmask & np.int64(allowed)
        keep = qmask != 0
        if not keep.any():
            raise BeliefError("no tracked pair is consistent with the run going on")
        self.cells, self.qmask = self.cells[keep], qmask[keep]

    def _relocalise(self, observation: int) -> None:
        """Every cell that may show ``observation``, with every monitor state reachable in one
        letter of that cell from a monitor state tracked so far."""
        s = self.system
        cells = np.flatnonzero(s.observations[:, observation]).astype(np.int64)
        if cells.size == 0:
            raise BeliefError(f"observation {observation} is impossible in the abstraction")
        tracked = int(np.bitwise_or.reduce(self.qmask)) if self.qmask.size else 0
        cls = self._cls[cells]
        qmask = np.zeros(cells.size, dtype=np.int64)
        for q in range(self.monitor.n_states):
            if tracked >> q & 1:
                qmask |= self._next[cls, q]
        self.cells, self.qmask = cells, qmask
        self.lost += 1


TRACKING_MARGIN = 0.5
"""Metres by which :func:`tracking_problem` enlarges the grid on every side of the arena."""


def tracking_problem(problem: Any, margin: float = TRACKING_MARGIN) -> Any:
    """``problem`` with its grid enlarged by ``margin`` (whole cells, so the cells stay aligned)
    in the position dimensions.

    The abstraction disables an input in a cell whose reachable set may leave the grid: the
    synthesizer never needs such a move, but a learner takes it, and when the run goes on the
    robot is still in the arena, possibly in a sliver between the arena's edge and the grid's
    outer cells. On the enlarged grid every cell of the arena has its successors (a step is
    shorter than ``margin``), so the tracked set always holds the true cell. The margin is
    covered by the ``outside`` proposition, as the world beyond the arena is.
    """
    import dataclasses

    from synthesis.problem import Box

    lb, ub = list(problem.state_lb), list(problem.state_ub)
    eta = np.broadcast_to(np.asarray(problem.eta, dtype=float), (problem.state_dim,))
    for d in problem.position_dims:
        step = float(np.ceil(margin / eta[d]) * eta[d])
        lb[d], ub[d] = lb[d] - step, ub[d] + step
    predicates = dict(problem.predicates)
    if problem.outside is not None:  # outside the original bounds stays the outside proposition
        pos = list(problem.position_dims)
        inner_lo = [problem.state_lb[d] for d in pos]
        inner_hi = [problem.state_ub[d] for d in pos]
        outer_lo, outer_hi = [lb[d] for d in pos], [ub[d] for d in pos]
        strips = []
        for k in range(len(pos)):
            below_hi, above_lo = list(outer_hi), list(outer_lo)
            below_hi[k] = inner_lo[k] - 1e-9
            above_lo[k] = inner_hi[k] + 1e-9
            strips += [Box(tuple(outer_lo), tuple(below_hi)), Box(tuple(above_lo), tuple(outer_hi))]
        predicates[problem.outside] = tuple(predicates.get(problem.outside, ())) + tuple(strips)
    return dataclasses.replace(
        problem, state_lb=tuple(lb), state_ub=tuple(ub), predicates=predicates
    )


BELIEF_ENCODING = "enlarged-grid/summary+map/4"
"""The version of :class:`BeliefObservation`'s encoding (part of a ``belief`` run's training
configuration: a trained model reads only the encoding it was trained on)."""


class BeliefObservation(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Replaces the sensor reading by the knowledge set, in a fixed-size form.

    ## Observation Space

    A flat float32 ``Box``, a summary followed by a map:

    - the summary, in the form of ``abocd_gym.wrappers.FullStateObservation`` (so that a network
      that learns from the full state can learn from it): the mean position of the possible
      cells (m), the mean ``cos, sin`` of their headings (unicycle), the share of possible cells
      that may be in each monitor state, the standard deviation of the positions (m) and
      ``log(1 + pairs) / log(1 + all pairs)``;
    - the map: entry ``(q, h, i, j)`` is 1 when some tracked pair has monitor state ``q`` and a
      cell in heading cell ``h`` and position bin ``(i, j)`` (the position grid coarsened by an
      integer factor to at most ``max_bins`` bins per axis).

    With one possible cell the summary is that cell's centre and monitor state: the full
    state up to the abstraction's resolution. The wrapper must sit directly on the sensor.
    """

    def __init__(self, env: gym.Env, max_bins: int = MAX_BINS) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, max_bins=max_bins)
        gym.Wrapper.__init__(self, env)
        from synthesis.abstraction.problem_abstraction import abstract_problem, problem_grid
        from synthesis.controller.refinement import quantizer_for

        problem = tracking_problem(env.unwrapped.control_problem)
        system = abstract_problem(problem)
        grid = problem_grid(problem)
        shape = tuple(int(v) for v in grid.n)
        if len(shape) < 2 or grid.size != system.n_states:
            raise ValueError("the belief observation needs a grid abstraction over the states")
        monitor = env.unwrapped.task.monitor
        self.tracker = KnowledgeTracker(system, monitor)
        self.grid = grid
        # a violation ends the episode: a run that goes on is in no violating monitor state
        self._alive = int(sum(1 << q for q in range(monitor.n_states) if not monitor.violating[q]))
        self._prune = bool(getattr(env.unwrapped, "terminate_on_violation", True))
        self._quantize = quantizer_for(problem)
        idx = grid.ids_to_indices(np.arange(grid.size))
        centres = grid.ids_to_points(np.arange(grid.size))
        self._xy = centres[:, :2]
        self._heading = (
            np.stack([np.cos(centres[:, 2]), np.sin(centres[:, 2])], axis=1)
            if (env.unwrapped.dynamics.state_dim == 3 and len(shape) > 2)
            else None
        )
        factor = [max(1, -(-n // max_bins)) for n in shape[:2]]
        bins = [-(-n // f) for n, f in zip(shape[:2], factor, strict=True)]
        rest_idx = np.zeros(grid.size, dtype=np.int64)
        stride = 1
        for d in range(2, len(shape)):
            rest_idx += idx[:, d] * stride
            stride *= shape[d]
        self._bin = (idx[:, 0] // factor[0]) + bins[0] * (
            (idx[:, 1] // factor[1]) + bins[1] * rest_idx
        )
        self._n_bins = bins[0] * bins[1] * stride
        self._n_q = self.tracker.monitor.n_states
        self._log_all = float(np.log1p(system.n_states * self._n_q))
        lo = np.asarray(env.unwrapped.layout.arena.lo, dtype=np.float32) - 1.0
        hi = np.asarray(env.unwrapped.layout.arena.hi, dtype=np.float32) + 1.0
        n_head = 0 if self._heading is None else 2
        span = float(np.max(hi - lo))
        low = [*lo.tolist(), *[-1.0] * n_head, *[0.0] * self._n_q, 0.0, 0.0, 0.0]
        high = [*hi.tolist(), *[1.0] * n_head, *[1.0] * self._n_q, span, span, 1.0]
        self._n_summary = len(low)
        low += [0.0] * (self._n_q * self._n_bins)
        high += [1.0] * (self._n_q * self._n_bins)
        self.observation_space = gym.spaces.Box(
            np.asarray(low, np.float32), np.asarray(high, np.float32), dtype=np.float32
        )

    def _encode(self, pairs: int) -> Array:
        t = self.tracker
        out = np.zeros(self.observation_space.shape, dtype=np.float32)
        xy = self._xy[t.cells]
        parts = [xy.mean(axis=0)]
        if self._heading is not None:
            parts.append(self._heading[t.cells].mean(axis=0))
        on = (t.qmask[:, None] >> np.arange(self._n_q)[None, :] & 1).astype(bool)
        parts += [on.mean(axis=0), xy.std(axis=0), [np.log1p(pairs) / self._log_all]]
        out[: self._n_summary] = np.concatenate([np.asarray(v, dtype=float) for v in parts])
        b = self._bin[t.cells]
        for q in range(self._n_q):
            out[self._n_summary + q * self._n_bins + b[on[:, q]]] = 1.0
        return np.clip(out, self.observation_space.low, self.observation_space.high)

    def reset(self, **kwargs: Any) -> tuple[Array, dict[str, Any]]:
        """Reset the environment and start the knowledge set from the first reading."""
        obs, info = self.env.reset(**kwargs)
        self.tracker.reset(self._quantize(obs))
        if self._prune and not info.get("violation", False):
            self.tracker.keep_states(self._alive)
        pairs = self.tracker.n_pairs
        return self._encode(pairs), {**info, "belief_pairs": pairs}

    def step(self, action: Any) -> tuple[Array, float, bool, bool, dict[str, Any]]:
        """Step, then advance the knowledge set by the action and the new reading."""
        a = int(np.asarray(action).reshape(()))
        obs, r, term, trunc, info = self.env.step(a)
        if not term:  # after a violation the robot may have left the abstraction's domain
            self.tracker.step(a, self._quantize(obs))
            if self._prune:
                self.tracker.keep_states(self._alive)
        pairs = self.tracker.n_pairs
        return self._encode(pairs), r, term, trunc, {**info, "belief_pairs": pairs}


__all__ = ["BELIEF_ENCODING", "MAX_BINS", "BeliefError", "BeliefObservation", "KnowledgeTracker"]
