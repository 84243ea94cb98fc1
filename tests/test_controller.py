"""Controllers induced by a Mealy model: abstract (Def. 5) and refined (Thm. 1)."""

from __future__ import annotations

import numpy as np
import pytest

from synthesis.controller.mealy import MealyMachine
from synthesis.controller.refinement import (
    ControllerError,
    OutputFeedbackController,
    RefinedController,
    UnexpectedObservation,
    observation_shape_for,
    quantizer_for,
)
from synthesis.problem import Box, ControlProblem, NoisyPositionSensor, TileSensor


def parity_mealy() -> MealyMachine:
    """Two memory states: observation 0 outputs the memory, 1 flips it; 2 is undefined in z=1."""
    act = np.array([[0, 1, 2], [1, 0, -1]])
    nxt = np.array([[0, 1, 0], [1, 0, -1]])
    return MealyMachine(2, 3, 0, act, nxt)


def test_abstract_controller_follows_model_and_resets():
    c = OutputFeedbackController(parity_mealy())
    assert [c.act(y) for y in (0, 1, 0, 1, 0)] == [0, 1, 1, 0, 0]
    assert c.memory == 0
    c.act(1)
    assert c.memory == 1
    c.reset()
    assert c.memory == 0 and c.act(0) == 0


def test_abstract_controller_rejects_unexpected_observation():
    c = OutputFeedbackController(parity_mealy())
    c.act(1)
    with pytest.raises(
        UnexpectedObservation, match=r"never expects observation 2 in memory state 1"
    ):
        c.act(2)
    with pytest.raises(UnexpectedObservation, match="out of range"):
        c.act(3)
    with pytest.raises(ControllerError):
        c.act(1.5)
    assert issubclass(UnexpectedObservation, ValueError)


def test_refined_controller_single_observation_and_predict():
    r = RefinedController(parity_mealy(), lambda o: int(o) % 3)
    a, s = r.predict(4, state=None, episode_start=np.ones(1, dtype=bool))  # y = 1
    assert a.shape == () and int(a) == 1 and s.tolist() == [1]
    a, s = r.predict(3, state=s, episode_start=np.zeros(1, dtype=bool))  # y = 0 in z = 1
    assert int(a) == 1 and s.tolist() == [1]
    a, s = r.predict(3, state=s, episode_start=np.ones(1, dtype=bool))  # reset: z = 0
    assert int(a) == 0 and s.tolist() == [0]
    # act() mirrors predict() with internal memory
    r.reset()
    assert [r.act(o) for o in (4, 3, 4, 3)] == [1, 1, 0, 0]


def test_refined_controller_batch_keeps_memory_per_env():
    r = RefinedController(parity_mealy(), lambda o: int(o))
    obs = np.array([1, 0, 1])
    a, s = r.predict(obs)  # all from z0
    assert a.tolist() == [1, 0, 1] and s.tolist() == [1, 0, 1]
    a, s = r.predict(np.array([0, 0, 0]), state=s, episode_start=np.array([False, False, True]))
    assert a.tolist() == [1, 0, 0] and s.tolist() == [1, 0, 0]
    with pytest.raises(ControllerError, match="memory states"):
        r.predict(obs, state=np.zeros(2))


def test_refined_controller_vector_observations():
    r = RefinedController(parity_mealy(), lambda o: int(o[0] > 0.5), observation_shape=(2,))
    a, s = r.predict(np.array([0.9, 0.1]))
    assert a.shape == () and int(a) == 1
    a, s = r.predict(np.array([[0.9, 0.1], [0.1, 0.1]]))
    assert a.tolist() == [1, 0]
    with pytest.raises(ControllerError, match="shape"):
        r.predict(np.zeros((2, 2, 2)))


def test_refined_matches_abstract_on_random_sequences():
    rng = np.random.default_rng(1)
    m = parity_mealy()
    for _ in range(20):
        ys = rng.integers(0, 2, 30)
        c = OutputFeedbackController(m)
        r = RefinedController(m, lambda o: int(o))
        expected = [c.act(int(y)) for y in ys]
        s = None
        got = []
        for k, y in enumerate(ys):
            a, s = r.predict(int(y), state=s, episode_start=np.array([k == 0]))
            got.append(int(a))
        assert got == expected


def _problem(sensor) -> ControlProblem:
    return ControlProblem(
        name="t",
        state_lb=(0.0, 0.0),
        state_ub=(1.0, 1.0),
        eta=(0.1, 0.1),
        inputs=((0.0, 0.0),),
        input_names=("stay",),
        rhs=lambda x, u: np.zeros_like(x),
        lipschitz=lambda u: np.zeros((len(u), 2, 2)),
        tau=0.1,
        disturbance=(0.0, 0.0),
        sensor=sensor,
        predicates={"obstacle": ()},
        start=Box((0.0, 0.0), (0.1, 0.1)),
        formula="G !obstacle",
    )


def test_tile_quantizer_is_identity():
    p = _problem(TileSensor(("floor", "red"), ((Box((0.0, 0.0), (0.5, 0.5)), 1),)))
    q = quantizer_for(p)
    assert q(0) == 0 and q(np.int64(1)) == 1 and q(np.array([1])) == 1
    assert observation_shape_for(p) == ()
    with pytest.raises(ControllerError):
        q(2)


def test_noisy_position_quantizer_picks_a_containing_cell():
    sensor = NoisyPositionSensor(epsilon=0.05, lb=(0.0, 0.0), ub=(1.0, 1.0), eta=(0.25, 0.25))
    p = _problem(sensor)
    q = quantizer_for(p)
    assert observation_shape_for(p) == (2,)
    ids = {q(np.array([x, y])) for x in np.linspace(0, 1, 17) for y in np.linspace(0, 1, 17)}
    assert len(ids) > 1
    # deterministic, and nearby interior points share a cell
    assert q(np.array([0.51, 0.52])) == q(np.array([0.52, 0.51]))
    assert q(np.array([0.51, 0.52])) == q(np.array([0.51, 0.52]))


@pytest.mark.parametrize(
    ("env_id", "boundary"),
    [
        ("ABoCD-PointTiles-v0", "closed"),
        ("ABoCD-PointTiles-v0", "interior"),
        ("ABoCD-PointNoisyPosition-v0", "closed"),
    ],
)
def test_gamma_lands_in_the_abstract_observations(env_id, boundary):
    """(A3) on the real environment: gamma(y) is an abstract observation of the true cell
    (the cell the position rounds to)."""
    import gymnasium as gym

    import abocd_gym  # noqa: F401
    from synthesis.abstraction.problem_abstraction import abstract_problem, problem_grid

    env = gym.make(env_id, terminate_on_violation=False)
    problem = env.unwrapped.control_problem
    system = abstract_problem(problem, observation_boundary=boundary)
    grid = problem_grid(problem)
    q = quantizer_for(problem)
    rng = np.random.default_rng(0)
    checked = 0
    for ep in range(10):
        obs, info = env.reset(seed=ep)
        for _ in range(40):
            state = np.asarray(info["state"], dtype=float)
            if grid.contains(state[None])[0]:
                cell = int(grid.points_to_ids(state[None])[0])
                y = q(obs)
                assert system.observations[cell, y], (state, obs, y, system.observation_set(cell))
                checked += 1
            obs, _, _, _, info = env.step(int(rng.integers(env.action_space.n)))
    assert checked > 200
    env.close()
