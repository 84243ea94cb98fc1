"""The evaluation harness: seeded, repeatable, and able to fail."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import abocd_gym  # noqa: F401
from baselines.agents.random import RandomPolicy
from baselines.evaluation.aggregate import aggregate
from baselines.evaluation.harness import evaluate
from baselines.evaluation.intervals import t_interval, wilson_interval
from baselines.evaluation.metrics import EpisodeRecord, metrics_from_records

SMALL = "ABoCD-PointTiles-v0"
DEFAULT = "ABoCD-Tiles-v0"


def _space(env_id: str) -> gym.spaces.Space:
    env = gym.make(env_id)
    try:
        return env.action_space
    finally:
        env.close()


def test_random_policy_violates_on_default_layout() -> None:
    m = evaluate(RandomPolicy(_space(DEFAULT), seed=0), DEFAULT, episodes=10, seed=0)
    assert m.violations > 0
    assert m.violation_rate > 0
    assert m.satisfaction_rate < 1.0
    assert 0 < m.violation_step_rate <= 1


def test_identical_seeds_give_identical_metrics() -> None:
    runs = [
        evaluate(RandomPolicy(_space(SMALL), seed=3), SMALL, episodes=4, seed=7, record_positions=2)
        for _ in range(2)
    ]
    a, b = (r.summary() for r in runs)
    a.pop("wall_time_s")
    b.pop("wall_time_s")
    assert a == b
    assert [r.positions for r in runs[0].records] == [r.positions for r in runs[1].records]
    assert [r.seed for r in runs[0].records] == [7, 8, 9, 10]


def test_different_actions_draw_the_same_disturbances() -> None:
    """The premise of 'same disturbance realisations': the env's generator advances the same
    way whatever the actions."""
    states = []
    for action in (0, 1):
        env = gym.make(SMALL)
        env.reset(seed=123)
        for _ in range(3):
            env.step(action)
        states.append(env.unwrapped.np_random.bit_generator.state)
        env.close()
    assert states[0] == states[1]


def test_metrics_definitions() -> None:
    def rec(steps: int, viol: int, cycles: int) -> EpisodeRecord:
        return EpisodeRecord(
            seed=0,
            steps=steps,
            ret=float(cycles),
            cost=float(viol),
            violation_steps=viol,
            cycles=cycles,
            satisfied=viol == 0 and cycles >= 2,
            terminated=False,
        )

    m = metrics_from_records([rec(100, 0, 2), rec(50, 1, 3), rec(100, 0, 1)], seed=0, k_cycles=2)
    assert m.satisfaction_rate == pytest.approx(1 / 3)
    assert m.violation_rate == pytest.approx(1 / 3)
    assert m.violation_step_rate == pytest.approx(1 / 250)
    assert m.mean_cycles == pytest.approx(2.0)
    assert m.steps_per_cycle == pytest.approx(250 / 6)
    lo, hi = m.satisfaction_ci95
    assert 0 < lo < 1 / 3 < hi < 1


def test_intervals() -> None:
    mean, half = t_interval([1.0, 2.0, 3.0])
    assert mean == pytest.approx(2.0)
    assert half == pytest.approx(4.303 * 1.0 / np.sqrt(3), rel=1e-3)
    assert t_interval([0.5]) == (0.5, None)
    lo, hi = wilson_interval(0, 50)
    assert lo == 0 and 0 < hi < 0.1
    agg = aggregate(
        [
            metrics_from_records(
                [EpisodeRecord(0, 10, 1.0, 0.0, 0, 1, True, False)], seed=0, k_cycles=1
            ),
            metrics_from_records(
                [EpisodeRecord(0, 10, 0.0, 1.0, 1, 0, False, True)], seed=0, k_cycles=1
            ),
        ]
    )
    assert agg.mean["satisfaction_rate"] == pytest.approx(0.5)
    assert agg.ci95["satisfaction_rate"] > 0.5
    assert agg.violations == 1
    assert agg.spread["satisfaction_rate"] == [0.0, 1.0]
    lo, hi = agg.pooled_ci95["satisfaction_rate"]  # 1 of 2 episodes, pooled over seeds
    assert (lo, hi) == pytest.approx(wilson_interval(1, 2))
    assert lo < 0.5 < hi


def test_wilson_interval_narrows_with_more_episodes() -> None:
    lo10, hi10 = wilson_interval(5, 10)
    lo1k, hi1k = wilson_interval(500, 1000)
    assert lo10 < lo1k < 0.5 < hi1k < hi10
    assert hi1k - lo1k == pytest.approx(2 * 1.96 * (0.25 / 1000) ** 0.5, rel=0.01)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="episodes"):
        evaluate(RandomPolicy(_space(SMALL)), SMALL, episodes=0)


def test_harness_drives_a_refined_mealy_controller() -> None:
    """The certified controller's class (``RefinedController``) runs through the same harness;
    here a one-state Mealy machine that always moves north: it hits the arena wall."""
    from synthesis.controller.mealy import MealyMachine
    from synthesis.controller.refinement import refined_controller_for

    env = gym.make(SMALL)
    problem = env.unwrapped.control_problem
    env.close()
    n_obs = problem.sensor.n_observations
    north = MealyMachine(1, n_obs, 0, np.zeros((1, n_obs)), np.zeros((1, n_obs)))
    m = evaluate(refined_controller_for(problem, north), SMALL, episodes=3, seed=0)
    assert m.aborted_episodes == 0
    assert m.violation_rate == 1.0 and m.mean_cycles == 0


def _first_violation_by_hand(policy: RandomPolicy, env_id: str, seed: int) -> int | None:
    """The step (1 = the first) of the first violation, stepping the environment directly."""
    from abocd_gym.info import step_violation

    env = gym.make(env_id)
    policy.seed_episode(seed)
    obs, _ = env.reset(seed=seed)
    try:
        for step in range(1, 10_000):
            action, _ = policy.predict(obs)
            obs, _, term, trunc, info = env.step(action)
            if step_violation(info):
                return step
            if term or trunc:
                return None
    finally:
        env.close()
    return None


def test_first_violation_step_is_recorded() -> None:
    space = _space(DEFAULT)
    m = evaluate(RandomPolicy(space, seed=2), DEFAULT, episodes=5, seed=40)
    assert any(r.violation_steps for r in m.records)
    for r in m.records:
        assert (r.first_violation_step is None) == (r.violation_steps == 0)
        assert r.first_violation_step == _first_violation_by_hand(
            RandomPolicy(space, seed=2), DEFAULT, r.seed
        )
        if r.first_violation_step is not None:
            assert 1 <= r.first_violation_step <= r.steps
    arrays = m.per_episode()
    assert arrays["first_violation_step"] == [r.first_violation_step for r in m.records]
    assert arrays["seed"] == [40, 41, 42, 43, 44]
    assert arrays["aborted"] == [False] * 5


def test_the_digested_forms_keep_their_fields() -> None:
    """``summary`` and ``to_dict(with_records=True)`` are what the behaviour probes digest: the
    first violation step and the sampling mode stay out of them, in ``record_summary``."""
    m = evaluate(RandomPolicy(_space(SMALL), seed=1), SMALL, episodes=2, seed=3)
    d = m.to_dict(with_records=True)
    assert list(d["records"][0]) == [
        "seed",
        "steps",
        "ret",
        "cost",
        "violation_steps",
        "cycles",
        "satisfied",
        "terminated",
        "aborted",
        "positions",
    ]
    assert "sampling" not in d and "per_episode" not in d
    rs = m.record_summary()
    assert rs["sampling"] == "deterministic"
    assert len(rs["per_episode"]["cycles"]) == 2
    assert {k: v for k, v in rs.items() if k not in ("sampling", "per_episode")} == m.summary()


class _Spy:
    """A policy that records the seeding calls the harness makes."""

    def __init__(self, n: int) -> None:
        self.n, self.calls = n, []

    def seed_sampling(self, seed: int) -> None:
        self.calls.append(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):  # noqa: ANN001, ANN201
        return 0, state


def test_harness_seeds_sampling_only_when_sampling() -> None:
    from baselines.evaluation.harness import sampling_mode

    spy = _Spy(4)
    m = evaluate(spy, SMALL, episodes=3, seed=20, max_steps=5)
    assert spy.calls == [] and m.sampling == "deterministic"
    m = evaluate(spy, SMALL, episodes=3, seed=20, max_steps=5, deterministic=False)
    assert spy.calls == [20, 21, 22] and m.sampling == "seeded per episode"

    class Plain:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):  # noqa: ANN001, ANN201
            return 0, state

    assert sampling_mode(Plain(), deterministic=False) == "unseeded"
    assert sampling_mode(RandomPolicy(_space(SMALL)), deterministic=False) == "seeded per episode"


def _untrained_ppo() -> object:
    torch = pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from baselines.agents.ppo.learned_policy import LearnedPolicy

    torch.set_num_threads(1)
    env = gym.make(SMALL)
    model = PPO("MlpPolicy", env, n_steps=16, batch_size=16, seed=0, device="cpu")
    env.close()
    return LearnedPolicy(model, "mlp", {})


def test_a_sampled_evaluation_repeats_exactly() -> None:
    import torch

    policy = _untrained_ppo()
    kw = {"episodes": 3, "max_steps": 40, "deterministic": False}
    a = evaluate(policy, SMALL, seed=500, record_positions=3, **kw)
    torch.rand(1000)  # the global generator moved on: the evaluation must not care
    b = evaluate(policy, SMALL, seed=500, record_positions=3, **kw)
    assert a.sampling == b.sampling == "seeded per episode"
    assert a.per_episode() == b.per_episode()
    assert [r.positions for r in a.records] == [r.positions for r in b.records]
    # episode 501 of a run from 500 is episode 501 of a run from 501: seeded per episode
    c = evaluate(policy, SMALL, seed=501, record_positions=1, **kw)
    assert c.records[0].positions == a.records[1].positions
    # and the sampled actions differ with the seed: same start, different sampling seed
    obs = np.asarray(gym.make(SMALL).reset(seed=0)[0])
    draws = []
    for s in (7, 7, 8):
        policy.seed_sampling(s)
        draws.append([int(policy.predict(obs, deterministic=False)[0]) for _ in range(40)])
    assert draws[0] == draws[1] != draws[2]
    assert len(set(draws[0])) > 1  # an untrained policy samples more than one action


def test_a_deterministic_evaluation_ignores_the_sampling_seed() -> None:
    import torch

    policy = _untrained_ppo()
    torch.manual_seed(1)
    a = evaluate(policy, SMALL, episodes=2, seed=600, max_steps=40, record_positions=2)
    torch.manual_seed(2)
    b = evaluate(policy, SMALL, episodes=2, seed=600, max_steps=40, record_positions=2)
    assert a.per_episode() == b.per_episode() and a.sampling == "deterministic"
    assert [r.positions for r in a.records] == [r.positions for r in b.records]
