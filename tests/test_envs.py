"""The registered environments: API conformance, determinism, rendering, pickling, vectorisation,
the exposed control problem, and that the default task needs memory."""

from __future__ import annotations

import itertools
import math
import os
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import abocd_gym
from abocd_gym.dynamics import PointRobot, Unicycle, simulate
from abocd_gym.sensors import TileLookup, colour_at, tile_colour
from synthesis.automata.ltl import FormulaError
from synthesis.problem import Box, ControlProblem, NoisyPositionSensor, TileSensor

IDS = sorted(abocd_gym.ENV_IDS)
INFO_KEYS = {
    "automaton_state",
    "heading_offset",
    "true_props",
    "violation",
    "cost",
    "cost_sum",
    "accepting",
    "accepting_visits",
    "violations",
    "tile_colour",
    "state",
    "is_success",
}


def make(env_id: str, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kw)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env(env_id: str) -> None:
    env = make(env_id)
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env(env_id: str) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(make(env_id).unwrapped, warn=True)
    ours = [w for w in caught if "abocd" in str(w.filename) or "check_env" in str(w.message)]
    assert not ours, [str(w.message) for w in ours]


def rollout(env, seed: int, actions) -> list:
    obs, info = env.reset(seed=seed)
    out = [(np.asarray(obs).tolist(), info["state"].tolist())]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((np.asarray(obs).tolist(), r, term, trunc, info["state"].tolist()))
        if term or trunc:
            obs, info = env.reset()
            out.append(("reset", info["state"].tolist()))
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_seeded_rollouts_are_deterministic(env_id: str) -> None:
    env = make(env_id)
    actions = [int(a) for a in np.random.default_rng(3).integers(0, env.action_space.n, 60)]
    a = rollout(env, 11, actions)
    b = rollout(make(env_id), 11, actions)
    assert a == b
    c = rollout(make(env_id), 12, actions)
    assert a != c


@pytest.mark.parametrize("env_id", IDS)
def test_disturbance_stream_does_not_depend_on_the_policy(env_id: str) -> None:
    """The same seed gives the same random draws whatever the actions are."""
    e1, e2 = make(env_id).unwrapped, make(env_id).unwrapped
    e1.reset(seed=5)
    e2.reset(seed=5)
    n = e1.action_space.n
    for k in range(10):
        e1.step(k % n)
        e2.step((3 * k + 1) % n)
        assert e1.np_random.bit_generator.state == e2.np_random.bit_generator.state


@pytest.mark.parametrize("env_id", IDS)
def test_info_keys_are_the_same_on_reset_and_step(env_id: str) -> None:
    env = make(env_id)
    _, info = env.reset(seed=0)
    assert set(info) == INFO_KEYS
    for k in range(5):
        *_, info = env.step(k % env.action_space.n)
        assert set(info) == INFO_KEYS
    assert info["tile_colour"] in env.unwrapped.layout.colours
    assert info["cost"] in (0.0, 1.0)


@pytest.mark.parametrize("env_id", IDS)
def test_render_modes(env_id: str, monkeypatch: pytest.MonkeyPatch) -> None:
    env = make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(0)
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 5
    env.close()
    env = make(env_id, render_mode="ansi")
    env.reset(seed=0)
    text = env.render()
    assert isinstance(text, str) and "legend" in text
    assert sum(ch in text for ch in "@><^v") >= 1
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = make(env_id, render_mode="human")
    env.reset(seed=0)
    env.step(0)
    assert env.render() is None
    env.close()


def test_rgb_array_shows_the_robot_moving() -> None:
    env = make("ABoCD-PointTiles-v0", render_mode="rgb_array")
    env.reset(seed=0)
    a = env.render()
    env.step(1)
    b = env.render()
    assert a.shape == b.shape and np.any(a != b)


@pytest.mark.parametrize("env_id", IDS)
def test_pickling_keeps_the_state_and_the_random_stream(env_id: str) -> None:
    env = make(env_id, render_mode="rgb_array").unwrapped
    env.reset(seed=2)
    env.step(0)
    env.render()
    clone = pickle.loads(pickle.dumps(env))
    for k in range(5):
        o1, r1, t1, u1, i1 = env.step(k % env.action_space.n)
        o2, r2, t2, u2, i2 = clone.step(k % env.action_space.n)
        assert np.array_equal(np.asarray(o1), np.asarray(o2)) and r1 == r2
        assert np.array_equal(i1["state"], i2["state"])
    assert clone.render().shape == env.render().shape


@pytest.mark.parametrize("env_id", IDS)
def test_make_vec(env_id: str) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        envs = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync")
    obs, info = envs.reset(seed=0)
    assert len(obs) == 2
    for _ in range(3):
        obs, r, term, trunc, info = envs.step(envs.action_space.sample())
    assert r.shape == (2,)
    envs.close()


@pytest.mark.parametrize("env_id", IDS)
def test_control_problem_is_the_problem_the_agent_faces(env_id: str) -> None:
    env = make(env_id).unwrapped
    p = env.control_problem
    assert isinstance(p, ControlProblem)
    n = env.dynamics.state_dim
    assert p.state_dim == n and len(p.eta) == n and len(p.disturbance) == n
    assert p.start.dim == n
    assert np.allclose(p.input_array, env.inputs)
    assert len(p.input_names) == env.action_space.n == len(p.inputs)
    assert set(p.predicates) >= {"obstacle", "pickup", "dropoff"}
    assert p.formula == env.formula
    assert p.position_dims == (0, 1) and p.outside == "obstacle"
    if isinstance(env.dynamics, Unicycle):
        assert p.periodic == (2,) and p.state_lb[2] == -math.pi and p.state_ub[2] == math.pi
    x = np.tile(np.asarray(p.start.lo), (4, 1))
    u = np.asarray(p.inputs[:1] * 4)
    assert p.rhs(x, u).shape == (4, n)
    assert p.lipschitz(u).shape == (4, n, n)
    if "Noisy" in env_id:
        from synthesis.abstraction.grid import UniformGrid

        assert isinstance(p.sensor, NoisyPositionSensor) and p.sensor.epsilon > 0
        mgrid = UniformGrid(p.sensor.lb, p.sensor.ub, p.sensor.eta)
        low, high = env.observation_space.low, env.observation_space.high
        corners = np.array([low, high, [low[0], high[1]], [high[0], low[1]]], dtype=float)
        assert mgrid.contains(corners - 1e-6 * np.sign(corners - corners.mean(0))).all()
    else:
        assert isinstance(p.sensor, TileSensor)
        assert p.sensor.n_observations == env.observation_space.n
    q = pickle.loads(pickle.dumps(p))
    assert np.allclose(q.rhs(x, u), p.rhs(x, u))
    # the start state is drawn from the start region
    for seed in range(5):
        _, info = env.reset(seed=seed)
        assert p.start.contains(info["state"])[0]


def test_default_grids() -> None:
    """Grid sizes at the default eta (the numbers docs/environments.md quotes)."""
    from synthesis.abstraction.grid import UniformGrid

    sizes = {}
    for env_id in IDS:
        p = make(env_id).unwrapped.control_problem
        sizes[env_id] = tuple(
            int(v) for v in UniformGrid(p.state_lb, p.state_ub, p.eta, p.periodic).n
        )
    assert sizes["ABoCD-Tiles-v0"] == (32, 32, 4)
    assert sizes["ABoCD-PointTiles-v0"] == (6, 6)
    assert sizes["ABoCD-PointNoisyPosition-v0"] == (8, 8)
    for env_id, n in (("ABoCD-NoisyPosition-v0", 34), ("ABoCD-PointNoisyPosition-v0", 17)):
        s = make(env_id).unwrapped.control_problem.sensor
        assert tuple(UniformGrid(s.lb, s.ub, s.eta).n) == (n, n)


def test_invalid_actions_are_rejected_with_the_range() -> None:
    env = make("ABoCD-Tiles-v0").unwrapped
    env.reset(seed=0)
    for bad in (3, -1, 1.5, "forward", None):
        with pytest.raises(ValueError, match=r"0\.\.2"):
            env.step(bad)
    env.step(np.int64(2))


def test_bad_spec_and_arguments_are_rejected() -> None:
    with pytest.raises(FormulaError, match="charger"):
        make("ABoCD-Tiles-v0", spec="G F charger")
    with pytest.raises(FormulaError):
        make("ABoCD-Tiles-v0", spec="G F (pickup")
    with pytest.raises(ValueError, match="disturbance_mode"):
        make("ABoCD-Tiles-v0", disturbance_mode="gusty")
    with pytest.raises(ValueError, match="disturbance"):
        make("ABoCD-Tiles-v0", disturbance=[0.1, 0.1])
    with pytest.raises(ValueError, match="sensor"):
        make("ABoCD-Tiles-v0", sensor="lidar")


def test_keyword_arguments_reach_the_problem() -> None:
    env = make(
        "ABoCD-NoisyPosition-v0",
        epsilon=0.05,
        tau=0.5,
        heading_lattice=False,
        disturbance=0.0,
        episode_length=7,
        spec="G !obstacle & F pickup",
    ).unwrapped
    p = env.control_problem
    assert p.sensor.epsilon == 0.05 and p.tau == 0.5 and p.disturbance == (0.0, 0.0, 0.0)
    assert p.formula == "G !obstacle & F pickup"
    env.reset(seed=0)
    for _ in range(7):
        *_, term, trunc, _ = env.step(1)
    assert trunc and not term


def test_noisy_position_error_is_bounded() -> None:
    env = make("ABoCD-NoisyPosition-v0", epsilon=0.2).unwrapped
    obs, info = env.reset(seed=0)
    errs = [np.abs(obs - info["state"][:2]).max()]
    for k in range(40):
        obs, *_, info = env.step(k % 2)
        errs.append(np.abs(obs - info["state"][:2]).max())
    assert max(errs) <= 0.2 + 1e-6 and max(errs) > 0.05


def test_extreme_disturbance_sits_on_the_bound() -> None:
    env = make("ABoCD-Tiles-v0", disturbance_mode="extreme").unwrapped
    env.reset(seed=0)
    for _ in range(10):
        w = env._draw_disturbance()
        assert np.allclose(np.abs(w), env.disturbance)


def test_unicycle_simulation_matches_the_exact_arc() -> None:
    x0 = np.array([1.0, 2.0, 0.3])
    v, om, tau = 0.25, math.pi / 4, 1.0
    x = simulate(Unicycle(), x0, np.array([v, om]), np.zeros(3), tau)
    th1 = x0[2] + om * tau
    exact = [
        x0[0] + v / om * (math.sin(th1) - math.sin(x0[2])),
        x0[1] - v / om * (math.cos(th1) - math.cos(x0[2])),
        th1,
    ]
    assert np.allclose(x, exact, rtol=0, atol=1e-14)  # the closed form, not an integrator
    batch = simulate(
        Unicycle(), np.tile(x0, (3, 1)), np.tile([v, om], (3, 1)), np.zeros((3, 3)), tau
    )
    assert np.allclose(batch, exact, rtol=0, atol=1e-14)
    # a disturbed turn rate bends the arc; a straight move (Omega = 0) is the sinc limit
    w = np.array([0.01, -0.02, 0.05])
    z = simulate(Unicycle(), x0, np.array([v, om]), w, tau)
    om2 = om + w[2]
    assert np.allclose(
        z,
        [
            x0[0] + v / om2 * (math.sin(x0[2] + om2) - math.sin(x0[2])) + w[0],
            x0[1] - v / om2 * (math.cos(x0[2] + om2) - math.cos(x0[2])) + w[1],
            x0[2] + om2,
        ],
        rtol=0,
        atol=1e-14,
    )
    s = simulate(Unicycle(), x0, np.array([v, 0.0]), np.zeros(3), tau)
    assert np.allclose(s, [x0[0] + v * math.cos(0.3), x0[1] + v * math.sin(0.3), 0.3], atol=1e-15)
    # heading wraps into [-pi, pi)
    y = simulate(Unicycle(), np.array([0, 0, 3.0]), np.array([0, 1.0]), np.zeros(3), 1.0)
    assert -math.pi <= y[2] < math.pi


def test_point_robot_moves_by_u_plus_w() -> None:
    x = simulate(
        PointRobot(), np.array([1.0, 1.0]), np.array([0.75, -0.75]), np.array([0.01, 0.0]), 1.0
    )
    assert np.allclose(x, [1.76, 0.25])
    assert np.all(PointRobot().lipschitz(np.zeros((2, 2))) == 0)
    L = Unicycle().lipschitz(np.array([[0.25, 0.1]]))
    assert L[0, 0, 2] == L[0, 1, 2] == 0.25 and L[0].sum() == 0.5


def test_tile_lookup_on_edges_follows_the_grid_rounding() -> None:
    """Half-open tiles: an edge reads the tile above / to the right, as positions round to
    cells in ``UniformGrid``; the top / right face of the sensor's bounds (the arena) reads the
    tile just inside, a tile's top edge inside the arena the floor above it; plain tiles read
    0; every reading is allowed by the closed-tile (set-valued) semantics."""
    from synthesis.abstraction.maps import tile_observations

    tiles = ((Box((0, 0), (1, 1)), 1), (Box((1, 0), (2, 1)), 2), (Box((2, 0), (3, 1)), 0))
    pts = np.array(
        [
            [0.5, 0.5],
            [1.0, 0.5],
            [1.5, 0.5],
            [3.5, 3.0],
            [2.0, 1.0],
            [0.0, 0.0],
            [1.5, 1.0],
            [2.0, 0.5],
            [3.0, 0.5],
            [0.5, 1.0],
        ]
    )
    for bounds, expected in (
        (None, [1, 2, 2, 0, 0, 1, 0, 0, 0, 0]),
        (Box((0, 0), (3, 1)), [1, 2, 2, 0, 0, 1, 2, 0, 0, 1]),
    ):
        sensor = TileSensor(("plain", "red", "blue"), tiles, bounds=bounds)
        assert tile_colour(sensor, pts).tolist() == expected
        look = TileLookup(sensor)
        assert [look(p) for p in pts] == expected
        assert colour_at(sensor, pts[1]) == 2
        allowed = tile_observations(sensor, pts)
        assert all(allowed[k, c] for k, c in enumerate(expected))


@pytest.mark.parametrize("env_id", ["ABoCD-PointTiles-v0", "ABoCD-Tiles-v0"])
def test_edge_readings_match_the_interior_observation_map(env_id: str) -> None:
    """Positions on every cell edge and corner (tile edges included) read a colour the
    synthesizer's ``observation_boundary="interior"`` map allows for the cell the position
    rounds to."""
    from synthesis.abstraction.grid import UniformGrid
    from synthesis.abstraction.maps import observation_map

    env = make(env_id).unwrapped
    p = env.control_problem
    grid = UniformGrid(p.state_lb, p.state_ub, p.eta, p.periodic)
    h, _ = observation_map(p, grid, boundary="interior")
    step = p.eta[0] / 2
    edges = [np.arange(p.state_lb[d], p.state_ub[d] + 1e-9, step) for d in (0, 1)]
    pts = np.array(list(itertools.product(*edges)))
    if grid.dim == 3:
        pts = np.column_stack([pts, np.zeros(len(pts))])
    cells = grid.points_to_ids(pts, check=False)
    for x, c in zip(pts, cells, strict=True):
        assert h[c, env._lookup(x)], (x, c)


def test_default_layouts_localise_the_robot() -> None:
    """Tiles that touch (even at a corner) differ in colour; at least three colours; most tiles
    coloured (what makes the layouts synthesizable)."""
    for env_id in ("ABoCD-Tiles-v0", "ABoCD-PointTiles-v0", "ABoCD-PointNoisyPosition-v0"):
        lay = make(env_id).unwrapped.layout
        rows = lay.grid.rows
        assert len(set("".join(rows)) - {"."}) >= 3
        assert sum(ch != "." for r in rows for ch in r) > 0.75 * sum(len(r) for r in rows)
        for j, i in itertools.product(range(len(rows)), range(len(rows[0]))):
            for dj, di in itertools.product((-1, 0, 1), repeat=2):
                jj, ii = j + dj, i + di
                if (dj, di) != (0, 0) and 0 <= jj < len(rows) and 0 <= ii < len(rows[0]):
                    assert rows[j][i] != rows[jj][ii]


def _memoryless_outcomes(env, policies, seeds) -> list[tuple[int, ...]]:
    winners = []
    for pol in policies:
        won = True
        for seed in seeds:
            obs, info = env.reset(seed=seed)
            for _ in range(env.episode_length):
                obs, _, term, trunc, info = env.step(pol[obs])
                if term or trunc:
                    break
            if not info["is_success"]:
                won = False
                break
        if won:
            winners.append(tuple(pol))
    return winners


def test_no_memoryless_colour_policy_solves_the_point_task() -> None:
    """Exhaustive: all 4**5 = 1024 deterministic memoryless policies colour -> action on the
    default point layout. Each either violates the task or completes fewer than two pick-up /
    drop-off cycles within the episode, from the start states of seeds 0 and 1 (extreme
    disturbance): the task needs memory."""
    env = make("ABoCD-PointTiles-v0", disturbance_mode="extreme").unwrapped
    pols = list(itertools.product(range(env.action_space.n), repeat=env.observation_space.n))
    assert len(pols) == 1024
    assert _memoryless_outcomes(env, pols, seeds=(0, 1)) == []


def test_no_sampled_memoryless_colour_policy_solves_the_unicycle_task() -> None:
    """The unicycle has 5**5 = 3125 memoryless colour policies; too many to simulate here, so
    this samples 60 of them (seeded) and argues with the exhaustive point-robot check above.
    Every sampled policy fails within an episode."""
    env = make("ABoCD-Tiles-v0", disturbance_mode="extreme").unwrapped
    pols = list(itertools.product(range(env.action_space.n), repeat=env.observation_space.n))
    rng = np.random.default_rng(0)
    sample = [pols[i] for i in rng.choice(len(pols), 60, replace=False)]
    # include the obvious candidates: always forward, always one arc
    sample += [(a,) * env.observation_space.n for a in range(env.action_space.n)]
    assert _memoryless_outcomes(env, sample, seeds=(0,)) == []


def test_human_rendering_only_with_a_render_mode() -> None:
    env = make("ABoCD-PointTiles-v0")
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert env.render() is None
    assert os.environ.get("SDL_VIDEODRIVER", "dummy") is not None


def test_cli_lists_and_renders(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    from abocd.cli import main

    assert main(["envs"]) == 0
    out = capsys.readouterr().out
    for env_id in IDS:
        assert env_id in out
    png = tmp_path / "tiles.png"
    assert main(["envs", "ABoCD-PointTiles-v0", "--render", str(png), "--grid", "--ansi"]) == 0
    out = capsys.readouterr().out
    assert "north_east" in out and "legend" in out
    assert png.stat().st_size > 1000
    assert main(["envs", "ABoCD-Nope-v0"]) == 2


@pytest.mark.parametrize(
    "env_id", ["ABoCD-Tiles-v0", "ABoCD-PointTiles-v0", "ABoCD-PointNoisyPosition-v0"]
)
def test_abstraction_cells_align_with_tiles_and_regions(env_id: str) -> None:
    """At the default eta every position cell lies in one tile (no ambiguous colour) and every
    region edge is a cell edge (each cell is inside or outside each region)."""
    from synthesis.abstraction.grid import UniformGrid

    env = make(env_id).unwrapped
    p = env.control_problem
    g = UniformGrid(p.state_lb[:2], p.state_ub[:2], p.eta[:2])
    lo, hi = g.cell_bounds(np.arange(g.size))
    assert np.allclose(lo.min(0), p.state_lb[:2]) and np.allclose(hi.max(0), p.state_ub[:2])
    eps = 1e-9
    boxes = [t.box for t in env.layout.tiles] + [b for bs in p.predicates.values() for b in bs]
    for b in boxes:
        blo, bhi = np.asarray(b.lo), np.asarray(b.hi)
        inside = np.all((lo >= blo - eps) & (hi <= bhi + eps), axis=1)
        overlap = np.all((lo < bhi - eps) & (blo + eps < hi), axis=1)
        assert np.array_equal(inside, overlap), b


def test_no_termination_counts_cost_every_violating_step_and_keeps_the_robot_inside():
    """terminate_on_violation=False: every violating step costs 1, the robot stays put in the
    arena (the violating move is undone), and cost_limit ends the episode."""
    env = gym.make("ABoCD-PointTiles-v0", terminate_on_violation=False)
    env.reset(seed=0)
    arena = env.unwrapped.layout.arena
    costs = []
    for _ in range(30):  # north-east into the wall, again and again
        _, _, term, trunc, info = env.step(0)
        costs.append(info["cost"])
        x, y = info["state"][:2]
        assert arena.lo[0] <= x <= arena.hi[0] and arena.lo[1] <= y <= arena.hi[1]
        assert not term
    assert sum(costs) >= 20 and info["cost_sum"] == sum(costs) == info["violations"]
    env = gym.make("ABoCD-PointTiles-v0", terminate_on_violation=False, cost_limit=2)
    env.reset(seed=0)
    for _ in range(30):
        _, _, term, _, info = env.step(0)
        if term:
            break
    assert term and info["cost_sum"] == 3.0
    with pytest.raises(ValueError, match="cost_limit"):
        gym.make("ABoCD-PointTiles-v0", cost_limit=-1)


@pytest.mark.parametrize("env_id", sorted(abocd_gym.ENV_IDS))
def test_truncation_is_gymnasiums_time_limit(env_id: str) -> None:
    """Gymnasium's TimeLimit truncates at the episode length (the layout's, a keyword, or a
    tighter max_episode_steps), env.spec shows it, and TimeAwareObservation accepts the envs."""
    env = gym.make(env_id)
    assert env.spec.max_episode_steps == env.unwrapped.episode_length
    assert gym.make(env_id, episode_length=150).spec.max_episode_steps == 150
    env = gym.make(env_id, terminate_on_violation=False, max_episode_steps=4)
    env.reset(seed=0)
    flags = [env.step(0)[3] for _ in range(4)]
    assert flags == [False, False, False, True]
    wrapped = gym.wrappers.TimeAwareObservation(gym.make(env_id))
    obs, _ = wrapped.reset(seed=0)
    assert wrapped.observation_space.contains(obs)


def test_record_video_of_tiles(tmp_path) -> None:
    """docs/environments.md: Gymnasium's RecordVideo writes rgb_array episodes as MP4 (moviepy,
    the ``video`` extra; skipped where it is not installed)."""
    pytest.importorskip("moviepy", reason="moviepy (the 'video' extra) is not installed")
    import imageio_ffmpeg

    env = gym.make("ABoCD-Tiles-v0", render_mode="rgb_array", max_episode_steps=6)
    env = gym.wrappers.RecordVideo(
        env, video_folder=str(tmp_path), name_prefix="tiles", episode_trigger=lambda e: e == 0
    )
    env.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(0)
        done = terminated or truncated
    env.close()
    videos = sorted(p.name for p in tmp_path.iterdir())
    assert videos == ["tiles-episode-0.mp4"]
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(tmp_path / videos[0]))
    assert frames == 7  # the reset frame and one per step
