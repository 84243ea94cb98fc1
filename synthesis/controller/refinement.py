"""Controllers induced by a Mealy model: abstract (Def. 5) and refined to the real robot (Thm. 1).

:class:`OutputFeedbackController` is the abstract controller ``C^`` of Def. 5 (``def:MtoCa``):
it reads abstract observations ``y^`` and returns abstract inputs ``u^``, keeping the model's
memory state. :class:`RefinedController` is the controller ``C`` of Thm. 1 (``thm:ABoCD``):
a real observation ``y`` is quantised by the relation ``gamma`` to an abstract observation (any
element of the set-valued ``gamma(y)`` is sound), the abstract controller picks ``u^`` and
``beta(u^) = u^`` is applied (the abstract inputs are the real robot's finite input set).
:meth:`RefinedController.predict` has the Stable-Baselines3 signature, so the evaluation
harness drives it exactly like a PPO policy.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from synthesis.abstraction.maps import measurement_quantizer
from synthesis.controller.mealy import MealyMachine
from synthesis.controller.stored import StoredController
from synthesis.problem import ControlProblem, NoisyPositionSensor, TileSensor

Quantizer = Callable[[Any], int]


class ControllerError(ValueError):
    """A controller was driven outside what it was built for."""


class UnexpectedObservation(ControllerError):
    """The controller reached an observation its model never expects in the current memory.

    By Thm. 1 this cannot happen on the real robot when the abstraction is sound; if it does, the
    abstraction (or the observation quantiser gamma) does not match the robot.
    """


class OutputFeedbackController:
    """The abstract output-feedback controller induced by a Mealy model (Def. 5).

    ``reset()`` returns to the initial memory state; ``act(y)`` applies ``action[z, y]`` and
    moves to ``next_state[z, y]``. The model may be a dense table or a compact stored form
    (sparse table, decision trees), read through its own ``lookup``.
    """

    def __init__(self, mealy: StoredController) -> None:
        self.mealy = mealy
        self.memory = int(mealy.initial)
        self.steps = 0

    def reset(self) -> None:
        """Back to the model's initial memory state."""
        self.memory = int(self.mealy.initial)
        self.steps = 0

    def act(self, y: int) -> int:
        """The abstract input for abstract observation ``y``; advances the memory."""
        u, z2 = self.lookup(self.memory, y, step=self.steps)
        self.memory = z2
        self.steps += 1
        return u

    def lookup(self, z: int, y: int, *, step: int | None = None) -> tuple[int, int]:
        """``(action[z, y], next_state[z, y])``; :class:`UnexpectedObservation` if undefined."""
        m = self.mealy
        try:
            yi = int(y)
        except (TypeError, ValueError):
            raise ControllerError(
                f"observation {y!r} is not an abstract observation index"
            ) from None
        if yi != y:
            raise ControllerError(f"observation {y!r} is not an integer observation index")
        where = f" at step {step}" if step is not None else ""
        if not 0 <= yi < m.n_observations:
            raise UnexpectedObservation(
                f"observation {yi}{where} is out of range: the controller reads observations "
                f"0..{m.n_observations - 1}"
            )
        if isinstance(m, MealyMachine):
            u, z2 = int(m.action[z, yi]), int(m.next_state[z, yi])
        else:
            a, n = m.lookup(np.array([z]), np.array([yi]))
            u, z2 = int(a[0]), int(n[0])
        if u < 0:
            raise UnexpectedObservation(
                f"the controller never expects observation {yi} in memory state {z}{where} "
                "(undefined entry of the model): the abstraction does not cover this run"
            )
        return u, z2


class RefinedController:
    """The controller of Thm. 1 for the real robot: ``u = C^(gamma(y_0) ... gamma(y_k))``.

    ``quantize`` maps one real observation to an abstract observation index (gamma).
    ``observation_shape`` is the shape of a single real observation (``()`` for a colour index,
    ``(2,)`` for a measured position); :meth:`predict` uses it to tell one observation from a
    batch of a vector environment, like Stable-Baselines3 does with the observation space.
    """

    def __init__(
        self,
        mealy: StoredController,
        quantize: Quantizer,
        *,
        observation_shape: tuple[int, ...] = (),
        name: str = "abocd",
        autoreset: str = "same_step",
    ) -> None:
        self.abstract = OutputFeedbackController(mealy)
        self.quantize = quantize
        self.observation_shape = tuple(observation_shape)
        self.name = name
        self.autoreset = autoreset

    @property
    def autoreset(self) -> str:
        """How ``episode_start`` is read in :meth:`predict`: ``"same_step"`` (SB3 vector envs,
        Gymnasium's SAME_STEP: the flagged observation is the new episode's first) or
        ``"next_step"`` (Gymnasium's default NEXT_STEP: the flagged observation is the old
        episode's last, which is not read; the next call starts from the initial memory)."""
        return self._autoreset

    @autoreset.setter
    def autoreset(self, mode: str) -> None:
        mode = str(getattr(mode, "name", mode)).lower()  # accepts gymnasium's AutoresetMode
        if mode not in ("same_step", "next_step"):
            raise ControllerError(
                f"autoreset must be 'same_step' or 'next_step' (Gymnasium's DISABLED needs no "
                f"mode: pass episode_start after your own reset), got {mode!r}"
            )
        self._autoreset = mode

    def match_autoreset(self, vector_env: Any) -> None:
        """Take the autoreset mode of a Gymnasium vector environment
        (``metadata["autoreset_mode"]``); an environment without one keeps the current mode."""
        mode = getattr(vector_env, "metadata", {}).get("autoreset_mode")
        if mode is not None and str(getattr(mode, "name", mode)).lower() != "disabled":
            self.autoreset = mode

    @property
    def mealy(self) -> StoredController:
        return self.abstract.mealy

    @property
    def memory(self) -> int:
        return self.abstract.memory

    def reset(self) -> None:
        """Back to the initial memory state (call at every episode start)."""
        self.abstract.reset()

    def act(self, observation: Any) -> int:
        """The input for one real observation; advances the memory."""
        return self.abstract.act(self.quantize(observation))

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Stable-Baselines3-style step: ``(actions, state)``.

        ``state`` is the array of memory states (one per environment; ``None`` = initial), and
        ``episode_start[i]`` resets the memory of environment ``i`` before it reads its
        observation. A single observation gives a 0-d action array; a batch gives ``(n,)``.
        The controller is deterministic; ``deterministic`` is accepted for compatibility.
        Under ``autoreset="next_step"`` (:meth:`match_autoreset`) a flagged observation, the
        final one of an ended episode, is not read: its action is 0 (the vector environment
        ignores it while it resets) and the memory goes back to the initial state.
        """
        obs = np.asarray(observation)
        batched = obs.ndim == len(self.observation_shape) + 1
        if not batched and obs.ndim != len(self.observation_shape):
            raise ControllerError(
                f"observation has shape {obs.shape}; expected {self.observation_shape} or a "
                f"batch (n, {', '.join(map(str, self.observation_shape))})"
            )
        batch = obs if batched else obs[None]
        n = len(batch)
        z0 = int(self.mealy.initial)
        if state is None:
            mem = np.full(n, z0, dtype=np.int64)
        else:
            mem = np.array(state, dtype=np.int64).reshape(-1)
            if mem.size != n:
                raise ControllerError(f"state holds {mem.size} memory states for {n} observations")
        if episode_start is not None:
            starts = np.asarray(episode_start, dtype=bool).reshape(-1)
            if starts.size not in (1, n):
                raise ControllerError(
                    f"episode_start has {starts.size} entries for {n} observations"
                )
            mem = np.where(np.broadcast_to(starts, (n,)), z0, mem)
        skip = np.zeros(n, dtype=bool)
        if self._autoreset == "next_step" and state is not None and episode_start is not None:
            skip = np.broadcast_to(np.asarray(episode_start, dtype=bool).reshape(-1), (n,))
        actions = np.empty(n, dtype=np.int64)
        for i in range(n):
            if skip[i]:
                actions[i], mem[i] = 0, z0
                continue
            u, mem[i] = self.abstract.lookup(int(mem[i]), self.quantize(batch[i]))
            actions[i] = u
        if not batched:
            # keep the single-env memory in sync for act() users
            self.abstract.memory = int(mem[0])
            return actions[0].reshape(()), mem
        return actions, mem


# --- gamma: real observation -> abstract observation ----------------------------------------


def _tile_quantizer(n_obs: int) -> Quantizer:
    def quantize(observation: Any) -> int:
        a = np.asarray(observation)
        if a.size != 1:
            raise ControllerError(f"a tile observation is one colour index, got shape {a.shape}")
        y = int(a.reshape(()))
        if not 0 <= y < n_obs or y != a.reshape(()):
            raise ControllerError(f"colour index {a.reshape(())!r} not in 0..{n_obs - 1}")
        return y

    return quantize


def quantizer_for(problem: ControlProblem) -> Quantizer:
    """gamma for ``problem``'s sensor: the colour index itself, or the measurement's cell.

    For the noisy position the abstraction's own measurement quantiser is used
    (:func:`synthesis.abstraction.maps.measurement_quantizer`), so the abstract observation
    indices agree with the abstraction the controller was synthesized on; a measurement on a
    cell edge is assigned to one of its cells deterministically (every cell of the set-valued
    gamma is sound).
    """
    sensor = problem.sensor
    if isinstance(sensor, TileSensor):
        return _tile_quantizer(sensor.n_observations)
    if isinstance(sensor, NoisyPositionSensor):
        return measurement_quantizer(problem)
    raise ControllerError(f"no observation quantiser for sensor {type(sensor).__name__}")


def observation_shape_for(problem: ControlProblem) -> tuple[int, ...]:
    """The shape of one real observation of ``problem``'s sensor."""
    if isinstance(problem.sensor, NoisyPositionSensor):
        return (len(problem.position_dims),)
    return ()


def refined_controller_for(
    problem: ControlProblem, mealy: StoredController, *, name: str = "abocd"
) -> RefinedController:
    """The Thm. 1 refinement of ``mealy`` for ``problem``'s robot and sensor."""
    return RefinedController(
        mealy,
        quantizer_for(problem),
        observation_shape=observation_shape_for(problem),
        name=name,
    )
