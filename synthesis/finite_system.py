"""The finite abstract system of the paper, as plain arrays.

``FiniteSystem`` is ``S^ = (X^, X^_0, U^, F^, Y^, H^)`` with the predicate map ``P^``: states are
grid cells, ``F^`` is stored in CSR form over (state, input) pairs, the observation map ``H^`` and
the predicate map are non-deterministic. Every synthesis engine and the certificate check read
this one structure.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import numpy as np

Array = np.ndarray


@dataclass
class FiniteSystem:
    """A finite system with non-deterministic observation and predicate maps.

    - ``succ_ptr`` (int64, ``n_states * n_inputs + 1``) and ``succ_idx`` (int32): the successors
      of pair ``p = state * n_inputs + input`` are ``succ_idx[succ_ptr[p]:succ_ptr[p + 1]]``; an
      empty range means the input is not enabled in the state (``F^(x, u) = {}``).
    - ``observations`` (bool, ``n_states x n_observations``): ``H^(x)``, never empty.
    - ``pred_may`` / ``pred_must`` (bool, ``n_states x len(propositions)``): proposition ``i``
      may / must hold in state ``x``. The possible valuations of ``x`` are all sets between
      ``must`` and ``may`` (a sound over-approximation of the cell's valuations).
    - ``initial`` (int): ``X^_0``.

    A valuation (a letter of the task automaton) is an int whose bit ``i`` is
    ``propositions[i]``.
    """

    n_states: int
    n_inputs: int
    succ_ptr: Array
    succ_idx: Array
    observations: Array
    propositions: tuple[str, ...]
    pred_may: Array
    pred_must: Array
    initial: Array
    input_names: tuple[str, ...] = ()
    observation_names: tuple[str, ...] = ()
    meta: dict[str, object] = field(default_factory=dict)

    @property
    def n_observations(self) -> int:
        return int(self.observations.shape[1])

    @property
    def n_transitions(self) -> int:
        return int(self.succ_ptr[-1])

    def successors(self, state: int, action: int) -> Array:
        p = state * self.n_inputs + action
        return self.succ_idx[self.succ_ptr[p] : self.succ_ptr[p + 1]]

    def enabled(self, state: int) -> Array:
        """Bool mask over inputs enabled in ``state``."""
        p = state * self.n_inputs
        ptr = self.succ_ptr[p : p + self.n_inputs + 1]
        return np.diff(ptr) > 0

    def observation_set(self, state: int) -> Array:
        return np.flatnonzero(self.observations[state])

    def valuations(self, state: int) -> list[int]:
        """All valuations (bitmasks over ``propositions``) the state may produce."""
        must = int(
            np.dot(self.pred_must[state].astype(np.int64), 1 << np.arange(len(self.propositions)))
        )
        free = [
            i
            for i in range(len(self.propositions))
            if self.pred_may[state, i] and not self.pred_must[state, i]
        ]
        out = []
        for k in range(1 << len(free)):
            v = must
            for j, i in enumerate(free):
                if k >> j & 1:
                    v |= 1 << i
            out.append(v)
        return out

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first inconsistency."""
        m = self.n_states * self.n_inputs
        if self.succ_ptr.shape != (m + 1,):
            raise ValueError(f"succ_ptr has shape {self.succ_ptr.shape}, expected ({m + 1},)")
        if self.succ_ptr[0] != 0 or np.any(np.diff(self.succ_ptr) < 0):
            raise ValueError("succ_ptr must start at 0 and be non-decreasing")
        if len(self.succ_idx) != self.succ_ptr[-1]:
            raise ValueError("succ_idx length does not match succ_ptr[-1]")
        if len(self.succ_idx) and (self.succ_idx.min() < 0 or self.succ_idx.max() >= self.n_states):
            raise ValueError("succ_idx names a state out of range")
        if self.observations.shape[0] != self.n_states or not self.observations.any(axis=1).all():
            raise ValueError("every state needs at least one observation")
        k = len(self.propositions)
        for name, a in (("pred_may", self.pred_may), ("pred_must", self.pred_must)):
            if a.shape != (self.n_states, k):
                raise ValueError(f"{name} has shape {a.shape}, expected ({self.n_states}, {k})")
        if np.any(self.pred_must & ~self.pred_may):
            raise ValueError("pred_must must imply pred_may")
        if len(self.initial) == 0:
            raise ValueError("the system has no initial state")

    def digest(self) -> str:
        """A SHA-256 over everything that defines the system (for controller files)."""
        h = hashlib.sha256()
        h.update(f"{self.n_states},{self.n_inputs},{','.join(self.propositions)}".encode())
        dynamics = (self.meta or {}).get("dynamics")
        if dynamics is not None:  # the robot's step the abstraction covers (problem_abstraction)
            h.update(f"dynamics:{dynamics}".encode())
        for a in (
            self.succ_ptr,
            self.succ_idx,
            self.observations,
            self.pred_may,
            self.pred_must,
            np.sort(self.initial),
        ):
            h.update(
                np.ascontiguousarray(a).astype(np.int64 if a.dtype != bool else bool).tobytes()
            )
        return h.hexdigest()


def from_successor_lists(
    successors: list[list[list[int]]],
    observations: Array,
    propositions: tuple[str, ...],
    pred_may: Array,
    pred_must: Array | None,
    initial: list[int] | Array,
    **kwargs: object,
) -> FiniteSystem:
    """Build a :class:`FiniteSystem` from nested lists ``successors[state][input] -> [states]``.

    Convenient for small hand-made systems in tests and examples.
    """
    n = len(successors)
    m = len(successors[0]) if n else 0
    ptr = [0]
    idx: list[int] = []
    for s in range(n):
        if len(successors[s]) != m:
            raise ValueError(f"state {s} lists {len(successors[s])} inputs, expected {m}")
        for u in range(m):
            idx.extend(sorted(set(successors[s][u])))
            ptr.append(len(idx))
    may = np.asarray(pred_may, dtype=bool).reshape(n, len(propositions))
    must = (
        np.zeros_like(may)
        if pred_must is None
        else np.asarray(pred_must, dtype=bool).reshape(may.shape)
    )
    sys = FiniteSystem(
        n_states=n,
        n_inputs=m,
        succ_ptr=np.asarray(ptr, dtype=np.int64),
        succ_idx=np.asarray(idx, dtype=np.int32),
        observations=np.asarray(observations, dtype=bool),
        propositions=tuple(propositions),
        pred_may=may,
        pred_must=must,
        initial=np.asarray(initial, dtype=np.int64),
        **kwargs,  # type: ignore[arg-type]
    )
    sys.validate()
    return sys
