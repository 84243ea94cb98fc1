"""The finite-memory output-feedback controller every engine produces (Def. 5, ``def:MtoCa``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Array = np.ndarray


@dataclass
class MealyMachine:
    """A deterministic model ``M`` read as a controller.

    In memory state ``z``, on observation ``y``, the controller applies input ``action[z, y]``
    and moves to ``next_state[z, y]``. ``-1`` marks an observation the closed loop cannot
    produce in ``z`` (the controller is undefined there, as Def. 5 allows).
    """

    n_states: int
    n_observations: int
    initial: int
    action: Array
    next_state: Array

    def __post_init__(self) -> None:
        self.action = np.asarray(self.action, dtype=np.int64).reshape(
            self.n_states, self.n_observations
        )
        self.next_state = np.asarray(self.next_state, dtype=np.int64).reshape(
            self.n_states, self.n_observations
        )
        if not 0 <= self.initial < max(self.n_states, 1):
            raise ValueError(f"initial memory state {self.initial} out of range")
        if np.any((self.action < 0) != (self.next_state < 0)):
            raise ValueError("action and next_state must be undefined (-1) at the same entries")
        if np.any(self.next_state >= self.n_states):
            raise ValueError("next_state names a memory state out of range")
