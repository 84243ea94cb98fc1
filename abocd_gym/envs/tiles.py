"""The tile-floor robot of the paper's Fig. 1 (colour sensor) and Fig. 2 (noisy position)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from abocd_gym.arguments import finite, per_dim
from abocd_gym.cost_mode import bump_and_turn, monitor_after_bump
from abocd_gym.distance import distance_field
from abocd_gym.dynamics import Dynamics, make_dynamics, simulate, wrap_angle
from abocd_gym.heading_hold import HeadingHold, hold_disturbance
from abocd_gym.layout import Layout, load
from abocd_gym.rendering import Renderer, ansi_background, ansi_map
from abocd_gym.sensors import TileLookup, measure_position
from abocd_gym.task import DEFAULT_SPEC, TaskMonitor
from synthesis.problem import Box, ControlProblem, NoisyPositionSensor, TileSensor

Array = np.ndarray

#: Built-in defaults per robot model (a layout's [robot] table and keyword arguments override).
ROBOT_DEFAULTS: dict[str, dict[str, Any]] = {
    "unicycle": {
        "speed": 0.25,
        "turn_rate": math.pi / 4,
        "tau": 1.0,
        "disturbance": [0.01, 0.01, 0.02],
        "eta": [0.25, 0.25, math.pi / 4],
        "episode_length": 300,
        "heading_lattice": False,
        "inputs": ["forward", "forward_left", "forward_right", "turn_left", "turn_right"],
    },
    "point": {
        "speed": 0.75,
        "tau": 1.0,
        "disturbance": [0.01, 0.01],
        "eta": [0.5, 0.5],
        "episode_length": 100,
    },
}
SENSOR_DEFAULTS: dict[str, Any] = {"epsilon": 0.1, "measurement_eta": [0.5, 0.5]}
SENSORS = ("tiles", "noisy_position")
DISTURBANCE_MODES = ("uniform", "extreme")


def robot_inputs(
    model: str, speed: float, turn_rate: float, names_wanted: Sequence[str] | None = None
) -> tuple[tuple[str, ...], Array]:
    """The finite input set of ``model``: names and the (n_inputs, 2) array of constant inputs.

    ``names_wanted`` selects (and orders) a subset of the model's named inputs.
    """
    names, u = _all_inputs(model, speed, turn_rate)
    if names_wanted is None:
        return names, u
    pick = []
    for name in names_wanted:
        if name not in names:
            raise ValueError(f"unknown input {name!r} for the {model} robot; known: {names}")
        pick.append(names.index(name))
    if len(set(pick)) != len(pick) or not pick:
        raise ValueError(f"robot inputs must be distinct and non-empty, got {list(names_wanted)}")
    return tuple(names[i] for i in pick), u[pick]


def _all_inputs(model: str, speed: float, turn_rate: float) -> tuple[tuple[str, ...], Array]:
    if model == "unicycle":
        names = ("forward", "forward_left", "forward_right", "turn_left", "turn_right")
        u = [
            (speed, 0.0),
            (speed, turn_rate),
            (speed, -turn_rate),
            (0.0, turn_rate),
            (0.0, -turn_rate),
        ]
    elif model == "point":
        names = ("north_east", "north_west", "south_west", "south_east")
        u = [(speed, speed), (-speed, speed), (-speed, -speed), (speed, -speed)]
    else:
        raise ValueError(f"unknown robot model {model!r}; known: point, unicycle")
    return names, np.asarray(u, dtype=float)


class TilesEnv(gym.Env):
    """
    ## Description

    A robot drives over a floor of square tiles (the running example of Schmuck & Zareian,
    "Abstraction-Based Output-Feedback Control with State-Based Specifications", Fig. 1). Most
    tiles are coloured; the robot's only sensor reads the colour of the tile under it. The task
    is an LTL formula over *regions* -- obstacles, a pick-up and a drop-off box -- that cut
    across tile boundaries, so the task's propositions are not observable: the robot has to
    remember where it has been. With ``sensor="noisy_position"`` (Fig. 2) the robot instead
    measures its position with an error of at most ``epsilon`` per coordinate.

    The default robot is a unicycle, ``x_dot = v cos(th) + w1``, ``y_dot = v sin(th) + w2``,
    ``th_dot = omega + w3`` with ``|w_i| <= disturbance[i]``; a point robot
    ``x_dot = u + w`` is the small variant. Each step holds one input of a finite set for the
    sampling time ``tau`` and moves by the exact solution (lines and circular arcs, the closed
    form the abstraction integrates with). The disturbance is drawn uniformly in its bound at
    every step (``disturbance_mode="extreme"``: each component at +-bound) and held for the
    step. With ``heading_lattice=True`` (the default layout) the unicycle turns by exact quarter
    turns: ``omega * tau`` is a whole number of heading cells, the heading carries
    no disturbance (``w3 = 0``) and is kept on its lattice, and the position is disturbed.

    The default task is ``G !obstacle & G F pickup & G F dropoff``: never touch an obstacle or
    leave the arena, and visit pick-up and drop-off again and again.

    ## Action Space

    ``Discrete(n_inputs)``, the synthesizer's input set in the same order. The unicycle offers
    the inputs its layout lists (``[robot] inputs``) out of:

    | name | input (v, omega) |
    |---|---|
    | forward | (v, 0) |
    | forward_left | (v, +omega) |
    | forward_right | (v, -omega) |
    | turn_left | (0, +omega) |
    | turn_right | (0, -omega) |

    ``ABoCD-Tiles-v0`` uses 0 forward, 1 forward_left, 2 forward_right with ``omega = pi/2``
    and ``v / omega = 1.5`` cells: each arc is a quarter turn that moves the robot 1.5 cells in
    x and in y.

    Point robot (speed ``s`` per axis, 0.75 m/s = 1.5 abstraction cells per step by default):
    0 north_east ``(s, s)``, 1 north_west ``(-s, s)``, 2 south_west ``(-s, -s)``, 3 south_east
    ``(s, -s)``. Diagonal moves of 1.5 cells keep the grid abstraction from "staying put" or
    slipping sideways (see ``docs/environments.md``). Actions outside the range raise
    ``ValueError``.

    ## Observation Space

    ``sensor="tiles"``: ``Discrete(n_colours)``, the index into ``layout.colours`` of the tile
    under the robot (0 = plain floor, also outside the arena). Tiles are half-open
    ``[lo, hi)``: on an edge shared by two tiles the robot reads the tile above / to the right,
    the cell its position rounds to in the abstraction grid (so the synthesizer's
    ``observation_boundary="interior"`` map is exact); on the outer top / right edge of the
    floor it reads the tile there. ``sensor="noisy_position"``: ``Box(2,)`` (float32), the
    position plus noise uniform in ``[-epsilon, epsilon]`` per coordinate, clipped to the arena
    grown by ``epsilon``. Extra observation modes are wrappers (:mod:`abocd_gym.wrappers`).

    ## Rewards

    A reward machine on the task's deterministic Buchi monitor, run on the true state:
    ``accept_reward`` (1.0) on each accepting monitor transition, ``violation_penalty`` (-1.0)
    when the monitor enters a violating state, and optionally potential-based shaping
    ``shaping * (gamma * phi(q') - phi(q))`` with ``phi(q) = -distance to acceptance``.
    ``distance_shaping = k > 0`` adds potential-based shaping ``gamma * phi(s') - phi(s)``
    (``gamma = shaping_gamma``) with ``phi`` in ``[0, k]`` growing along the shortest
    obstacle-free path to the region the automaton needs next (:mod:`abocd_gym.distance`) and
    ``phi = 0`` at termination, so the optimal policies are unchanged (off by default).

    ## Starting State

    Uniform in the layout's start region (position box and, for the unicycle, a heading interval
    within one heading cell of the default abstraction).

    ## Episode End

    Termination: a violation (obstacle touched or arena left), when ``terminate_on_violation``
    (default). Otherwise (the cost mode) the violating move is undone and the robot bumps and
    turns (:mod:`abocd_gym.cost_mode`): it is put back where it was, a unicycle's heading turns
    by a half turn (on the heading lattice when ``heading_lattice``), the monitor keeps its
    state, the step costs 1 and counts as a violation, and the episode goes on. The half turn
    (none on a bump right after a bump) keeps a way out: every unicycle input drives forward,
    and the last move's mirror image retraces it. With ``cost_limit`` the episode terminates
    once its cost exceeds the limit. Truncation: after ``episode_length`` steps (the layout's
    unless given), by Gymnasium's ``TimeLimit`` that the registered ids put around the
    environment (``env.spec.max_episode_steps``; ``TimeAwareObservation`` works;
    ``gym.make(..., max_episode_steps=N)`` adds a tighter limit). An explicit
    ``episode_length=N`` also truncates inside the environment; ``TilesEnv`` built directly
    without it never truncates by itself.

    ## Information

    Every ``reset`` and ``step`` returns the same keys: ``automaton_state`` (int),
    ``true_props`` (tuple of true propositions), ``violation`` (this step violated the task),
    ``cost`` (1.0 on every violating step, the Safety-Gymnasium convention; with
    ``violation_penalty=0`` the cost stays out of the reward, as there), ``cost_sum`` (this
    episode's cost so far), ``accepting`` (this step took
    an accepting transition), ``accepting_visits`` (so far), ``violations`` (so far),
    ``tile_colour`` (name of the colour under the robot), ``state`` (the true continuous state,
    for analysis only; with ``heading_hold`` its heading is the lattice one), ``heading_offset``
    (the physical heading minus it) and ``is_success`` (no violation and at least
    ``success_visits`` accepting visits; read at episode end by stable-baselines3).

    ## Arguments

    ```python
    gym.make("ABoCD-Tiles-v0", layout="tiles4x4", robot=None, sensor="tiles", spec=None,
             disturbance=None, disturbance_mode="uniform", epsilon=None, measurement_eta=None,
             tau=None, speed=None, turn_rate=None, eta=None, episode_length=None,
             heading_lattice=None, terminate_on_violation=True, accept_reward=1.0,
             violation_penalty=-1.0, shaping=0.0, shaping_gamma=0.99, distance_shaping=0.0,
             success_visits=2, cost_limit=None, heading_hold=None, render_mode=None)
    ```

    ``layout``: a TOML file path, a built-in layout name or a :class:`Layout`. ``None`` for any
    robot, sensor or task parameter means: the layout's value, else the model's default. ``eta``
    is the default abstraction resolution per state dimension (exposed in ``control_problem``,
    not used by the simulation); ``measurement_eta`` the measurement grid of the noisy position
    sensor for the abstraction (its bounds are chosen so that its cells cover every possible
    measurement). ``heading_hold={"gain": k, "compass_error": eps}`` (with ``heading_lattice``)
    disturbs the physical heading by ``w3`` and holds it on the lattice heading with an inner
    compass loop (:mod:`abocd_gym.heading_hold`); ``heading_offset`` is their difference.

    The control problem the environment poses is ``env.unwrapped.control_problem``
    (:class:`synthesis.problem.ControlProblem`), so the synthesizer gets the same problem.
    """

    metadata = {"render_modes": ["human", "rgb_array", "ansi"], "render_fps": 8}

    def __init__(
        self,
        layout: str | Layout | None = "tiles4x4",
        robot: str | None = None,
        sensor: str = "tiles",
        spec: str | None = None,
        disturbance: float | Sequence[float] | None = None,
        disturbance_mode: str = "uniform",
        epsilon: float | None = None,
        measurement_eta: float | Sequence[float] | None = None,
        tau: float | None = None,
        speed: float | None = None,
        turn_rate: float | None = None,
        eta: Sequence[float] | None = None,
        episode_length: int | None = None,
        terminate_on_violation: bool = True,
        accept_reward: float = 1.0,
        violation_penalty: float = -1.0,
        shaping: float = 0.0,
        shaping_gamma: float = 0.99,
        distance_shaping: float = 0.0,
        success_visits: int = 2,
        cost_limit: float | None = None,
        heading_lattice: bool | None = None,
        heading_hold: dict[str, float] | None = None,
        render_mode: str | None = None,
    ) -> None:
        self.layout: Layout = load(layout if layout is not None else "tiles4x4")
        lay_robot = self.layout.defaults("robot")
        lay_sensor = self.layout.defaults("sensor")
        lay_task = self.layout.defaults("task")
        model = robot or lay_robot.get("model", "unicycle")
        if model not in ROBOT_DEFAULTS:
            raise ValueError(f"unknown robot {model!r}; known: {', '.join(ROBOT_DEFAULTS)}")
        base = dict(ROBOT_DEFAULTS[model])
        if lay_robot.get("model", model) == model:  # the layout's robot table is for this model
            base.update({k: v for k, v in lay_robot.items() if k != "model"})

        def pick(name: str, value: Any) -> Any:
            return base[name] if value is None else value

        self.model = model
        self.dynamics: Dynamics = make_dynamics(model)
        n = self.dynamics.state_dim
        self.tau = finite(pick("tau", tau), "tau")
        self.speed = finite(pick("speed", speed), "speed")
        self.turn_rate = (
            finite(pick("turn_rate", turn_rate), "turn_rate") if model == "unicycle" else 0.0
        )
        self.episode_length = int(pick("episode_length", episode_length))
        # the registered ids truncate with Gymnasium's TimeLimit (make_tiles_env) at this
        # length; an explicit episode_length= truncates inside the (unwrapped) env too
        self._truncate_inside = episode_length is not None
        self.disturbance = per_dim(pick("disturbance", disturbance), n, "disturbance")
        self.eta = per_dim(pick("eta", eta), n, "eta")
        if not self.tau > 0:
            raise ValueError(f"tau must be positive, got {self.tau}")
        if np.any(self.eta <= 0):
            raise ValueError(f"eta must be positive, got {self.eta.tolist()}")
        if self.episode_length < 1:
            raise ValueError(f"episode_length must be >= 1, got {self.episode_length}")
        if np.any(self.disturbance < 0):
            raise ValueError(f"disturbance bounds must be >= 0, got {self.disturbance.tolist()}")
        if disturbance_mode not in DISTURBANCE_MODES:
            raise ValueError(
                f"unknown disturbance_mode {disturbance_mode!r}; known: {DISTURBANCE_MODES}"
            )
        self.disturbance_mode = disturbance_mode
        if sensor not in SENSORS:
            raise ValueError(f"unknown sensor {sensor!r}; known: {', '.join(SENSORS)}")
        self.sensor_kind = sensor
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; known: {self.metadata['render_modes']}"
            )
        self.render_mode = render_mode
        self.terminate_on_violation = bool(terminate_on_violation)
        self.success_visits = int(success_visits)
        if cost_limit is not None and not cost_limit >= 0:
            raise ValueError(f"cost_limit must be >= 0, got {cost_limit}")
        self.cost_limit = None if cost_limit is None else float(cost_limit)

        self.input_names, self.inputs = robot_inputs(
            model, self.speed, self.turn_rate, base.get("inputs")
        )
        lattice = pick("heading_lattice", heading_lattice) if model == "unicycle" else False
        self.heading_lattice = bool(lattice)
        self.heading_hold = HeadingHold.of(heading_hold) if model == "unicycle" else None
        if self.heading_hold is not None and not self.heading_lattice:
            raise ValueError("heading_hold needs heading_lattice: the reference turns by cells")
        self.heading_offset = 0.0  # physical heading - lattice heading (heading_hold)
        if self.heading_lattice:
            turn = self.turn_rate * self.tau / self.eta[2]
            if self.disturbance[2] != 0 and self.heading_hold is None:
                raise ValueError("heading_lattice needs a heading disturbance bound of 0")
            if abs(turn - round(turn)) > 1e-9:
                raise ValueError(
                    f"heading_lattice needs turn_rate * tau ({self.turn_rate * self.tau}) to be a "
                    f"whole number of heading cells (eta[2] = {self.eta[2]})"
                )
        self.action_space = spaces.Discrete(len(self.inputs))

        arena = self.layout.arena
        self.formula = spec if spec is not None else lay_task.get("spec", DEFAULT_SPEC)
        self.task = TaskMonitor(
            self.formula,
            self.layout.predicates(),
            arena,
            accept_reward=accept_reward,
            violation_penalty=violation_penalty,
            shaping=shaping,
            gamma=shaping_gamma,
        )

        # potential-based shaping on the path distance to the region the automaton needs next
        self.distance_shaping = float(distance_shaping)
        self.distance_field = (
            distance_field(self.task, scale=self.distance_shaping)
            if self.distance_shaping
            else None
        )
        self._phi = 0.0

        self._colour_sensor = TileSensor(
            self.layout.colours, self.layout.sensor_tiles, bounds=arena
        )
        self._lookup = TileLookup(self._colour_sensor)
        self._colour = 0
        if sensor == "tiles":
            self.sensor: TileSensor | NoisyPositionSensor = self._colour_sensor
            self.observation_space = spaces.Discrete(len(self.layout.colours))
        else:
            eps = lay_sensor.get("epsilon", SENSOR_DEFAULTS["epsilon"])
            eps = finite(eps if epsilon is None else epsilon, "epsilon")
            if eps < 0:
                raise ValueError(f"epsilon must be >= 0, got {eps}")
            m_eta = measurement_eta
            if m_eta is None:
                m_eta = lay_sensor.get("measurement_eta", SENSOR_DEFAULTS["measurement_eta"])
            m_eta = per_dim(m_eta, 2, "measurement_eta")
            if np.any(m_eta <= 0):
                raise ValueError(f"measurement_eta must be positive, got {m_eta.tolist()}")
            m_lo = np.asarray(arena.lo) - eps
            m_hi = np.asarray(arena.hi) + eps
            # grid bounds whose cells (centred at multiples of eta) cover every measurement
            g_lo = m_eta * np.floor((m_lo + m_eta / 2) / m_eta + 1e-9)
            g_hi = m_eta * np.ceil((m_hi - m_eta / 2) / m_eta - 1e-9)
            self.sensor = NoisyPositionSensor(
                eps,
                tuple(float(v) for v in g_lo),
                tuple(float(v) for v in g_hi),
                tuple(float(v) for v in m_eta),
            )
            self.observation_space = spaces.Box(
                low=m_lo.astype(np.float32), high=m_hi.astype(np.float32), dtype=np.float32
            )

        lo = list(self.layout.start.lo)
        hi = list(self.layout.start.hi)
        if model == "unicycle":
            head = self.layout.start_heading or (-math.pi, math.pi)
            lo.append(head[0])
            hi.append(head[1])
        self.start_box = Box(tuple(lo), tuple(hi))
        self.state_lb = tuple(float(v) for v in arena.lo) + ((-math.pi,) if n == 3 else ())
        self.state_ub = tuple(float(v) for v in arena.hi) + ((math.pi,) if n == 3 else ())
        self.control_problem = self._make_problem()

        self.state = np.array(self.start_box.lo, dtype=float)
        self.automaton_state = self.task.monitor.initial
        self.steps = 0
        self.accepting_visits = 0
        self.violations = 0
        self.cost_sum = 0.0
        self._bumped = False
        self.trail: list[Array] = []
        self._renderer: Renderer | None = None
        self._ansi_background: list[list[str]] | None = None

    # --- the control problem -------------------------------------------------------------------

    def _make_problem(self) -> ControlProblem:
        name = f"{self.layout.name}-{self.model}-{self.sensor_kind}"
        return ControlProblem(
            name=name,
            state_lb=self.state_lb,
            state_ub=self.state_ub,
            eta=tuple(float(v) for v in self.eta),
            inputs=tuple(tuple(float(c) for c in u) for u in self.inputs),
            input_names=self.input_names,
            rhs=self.dynamics.rhs,
            lipschitz=self.dynamics.lipschitz,
            flow=self.dynamics.flow,
            tau=self.tau,
            disturbance=hold_disturbance(self.heading_hold, self.speed, self.disturbance),
            sensor=self.sensor,
            predicates=self.layout.predicates(),
            start=self.start_box,
            formula=self.formula,
            periodic=self.dynamics.periodic,
            lattice_dims=(2,) if self.heading_lattice else (),
            outside="obstacle",
            position_dims=(0, 1),
            extra={
                "layout": self.layout.name,
                "robot": self.model,
                "sensor": self.sensor_kind,
                "episode_length": self.episode_length,
                # the sensor reads half-open tiles, so the "interior" observation map is exact
                "observation_boundary": "interior",
            },
        )

    # --- gymnasium API -------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        lo = np.asarray(self.start_box.lo)
        hi = np.asarray(self.start_box.hi)
        self.state = self.np_random.uniform(lo, hi)
        if self.heading_hold is not None:
            bound = self.heading_hold.bound(float(self.disturbance[2]))
            self.heading_offset = float(self.np_random.uniform(-bound, bound))
        if options and "state" in options:
            s = np.asarray(options["state"], dtype=float)
            if s.shape != self.state.shape:
                raise ValueError(f"options['state'] must have shape {self.state.shape}")
            self.state = s.copy()
        self.steps = 0
        self.accepting_visits = 0
        self.violations = 0
        self._bumped = False  # the last step was a cost-mode bump (abocd_gym.cost_mode)
        t = self.task.start(self.state)
        self.cost_sum = float(t.violation)
        self.automaton_state = t.state
        self.accepting_visits += int(t.accepting)
        self.violations += int(t.violation)
        self.trail = [self.state[:2].copy()]
        if self.distance_field is not None:
            self._phi = self.distance_field.potential(self.state, self.automaton_state)
        obs = self._observe()
        info = self._info(t.violation, t.accepting)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any):
        a = self._check_action(action)
        w = self._draw_disturbance()
        prev_state, prev_q = self.state.copy(), self.automaton_state
        if self.heading_hold is None:
            self.state = simulate(self.dynamics, self.state, self.inputs[a], w, self.tau)
        else:  # the lattice arc, then the inner loop's deviation from it
            e = self.np_random.uniform(-1.0, 1.0) * self.heading_hold.compass_error
            dev, self.heading_offset = self.heading_hold.step(
                float(self.state[2]), self.inputs[a], self.tau, self.heading_offset, w[2], e
            )
            self.state = simulate(
                self.dynamics, self.state, self.inputs[a], w * [1, 1, 0], self.tau
            )
            self.state[:2] += dev
        if self.heading_lattice:  # quarter turns are exact: keep the heading on its lattice
            e = self.eta[2]
            self.state[2] = wrap_angle(float(np.round(self.state[2] / e) * e))
        t = self.task.step(self.automaton_state, self.state)
        self.steps += 1
        self.automaton_state = t.state
        self.accepting_visits += int(t.accepting)
        # every step that reaches a violating monitor state costs 1 (not only the first)
        violation = bool(self.task.monitor.violating[t.state])
        if violation:
            self.violations += 1
            self.cost_sum += 1.0
        terminated = bool(violation and self.terminate_on_violation)
        if violation and not self.terminate_on_violation:  # cost mode: bump and turn
            lattice = float(self.eta[2]) if self.heading_lattice else None
            dims = self.dynamics.periodic
            self.state = bump_and_turn(prev_state, dims, lattice, again=self._bumped)
            self.automaton_state = monitor_after_bump(self.task, prev_q, self.state)
        self._bumped = bool(violation and not self.terminate_on_violation)
        if self.cost_limit is not None and self.cost_sum > self.cost_limit:
            terminated = True
        truncated = bool(
            self._truncate_inside and self.steps >= self.episode_length and not terminated
        )
        reward = t.reward
        if self.distance_field is not None:  # phi = 0 at termination (Ng et al. 1999)
            phi = (
                0.0
                if terminated
                else self.distance_field.potential(self.state, self.automaton_state)
            )
            reward += self.task.gamma * phi - self._phi
            self._phi = phi
        self.trail.append(self.state[:2].copy())
        obs = self._observe()
        info = self._info(violation, t.accepting)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode= to gym.make "
                f"(one of {self.metadata['render_modes']})"
            )
            return None
        if self.render_mode == "ansi":
            res = min(float(self.eta[0]), 0.25)
            if self._ansi_background is None:  # static: tiles and regions, computed once
                self._ansi_background = ansi_background(self.layout, res)
            return ansi_map(
                self.layout, self.state, resolution=res, background=self._ansi_background
            )
        if self._renderer is None:
            self._renderer = Renderer(self.layout)
        if self.render_mode == "rgb_array":
            return self._renderer.rgb_array(self.state, self.trail)
        self._renderer.human(self.state, self.trail, self.metadata["render_fps"])
        return None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        d = self.__dict__.copy()
        d["_renderer"] = None  # pygame surfaces and windows do not pickle
        return d

    # --- helpers -------------------------------------------------------------------------------

    def _check_action(self, action: Any) -> int:
        n = int(self.action_space.n)
        try:
            arr = np.asarray(action)
            ok = arr.ndim == 0 and np.issubdtype(arr.dtype, np.integer)
            a = int(arr) if ok else None
        except (TypeError, ValueError):
            a = None
        if a is None or not 0 <= a < n:
            raise ValueError(
                f"invalid action {action!r}: expected an integer in 0..{n - 1} "
                f"({', '.join(f'{i}={s}' for i, s in enumerate(self.input_names))})"
            )
        return a

    def _draw_disturbance(self) -> Array:
        """Always exactly ``state_dim`` draws, whatever the mode."""
        r = self.np_random.uniform(-1.0, 1.0, size=len(self.disturbance))
        if self.disturbance_mode == "extreme":
            r = np.where(r >= 0, 1.0, -1.0)
        return r * self.disturbance

    def _observe(self):
        self._colour = self._lookup(self.state)
        if isinstance(self.sensor, TileSensor):
            return self._colour
        m = measure_position(self.sensor, self.state, self.np_random)
        low, high = self.observation_space.low, self.observation_space.high
        return np.clip(m, low, high).astype(np.float32)

    def _info(self, violation: bool, accepting: bool) -> dict[str, Any]:
        colour = self._colour
        return {
            "automaton_state": int(self.automaton_state),
            "true_props": self.task.true_props(self.state),
            "violation": bool(violation),
            "cost": 1.0 if violation else 0.0,
            "cost_sum": float(self.cost_sum),
            "accepting": bool(accepting),
            "accepting_visits": int(self.accepting_visits),
            "violations": int(self.violations),
            "tile_colour": self.layout.colours[colour],
            "state": self.state.copy(),
            "heading_offset": float(self.heading_offset),
            "is_success": bool(
                self.violations == 0 and self.accepting_visits >= self.success_visits
            ),
        }


def make_tiles_env(**kwargs: Any) -> gym.Env:
    """The registered ids' entry point: :class:`TilesEnv` wrapped in Gymnasium's ``TimeLimit``
    at its ``episode_length`` (so ``env.spec.max_episode_steps`` and ``TimeAwareObservation``
    see the horizon; ``gym.make(..., max_episode_steps=N)`` adds a tighter one)."""
    from gymnasium.wrappers import TimeLimit

    env = TilesEnv(**kwargs)
    return TimeLimit(env, max_episode_steps=env.episode_length)
