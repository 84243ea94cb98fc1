"""Small example control problems (tests, demos): a point robot and a unicycle."""

from __future__ import annotations

import numpy as np

from synthesis.problem import Box, ControlProblem, NoisyPositionSensor, TileSensor

Array = np.ndarray


def example_point_robot(*, noisy: bool = False) -> ControlProblem:
    """A point robot ``x_dot = u + w`` in [0, 4]^2 with 8 directions (tiles or noisy position)."""
    v = 1.0
    dirs = [(np.cos(a), np.sin(a)) for a in np.arange(8) * np.pi / 4]
    inputs = tuple((v * c, v * s) for c, s in dirs) + ((0.0, 0.0),)
    names = tuple(f"d{k * 45}" for k in range(8)) + ("stop",)

    def rhs(x: Array, u: Array) -> Array:
        return np.array(u[:, :2], dtype=float, copy=True)

    def lipschitz(u: Array) -> Array:
        return np.zeros((len(u), 2, 2))

    if noisy:
        sensor: TileSensor | NoisyPositionSensor = NoisyPositionSensor(
            0.15, (0.0, 0.0), (4.0, 4.0), (0.5, 0.5)
        )
    else:
        sensor = TileSensor(
            ("plain", "red", "blue"),
            ((Box((0.0, 0.0), (1.0, 1.0)), 1), (Box((3.0, 3.0), (4.0, 4.0)), 2)),
        )
    return ControlProblem(
        name="example-point" + ("-noisy" if noisy else ""),
        state_lb=(0.0, 0.0),
        state_ub=(4.0, 4.0),
        eta=(0.2, 0.2),
        inputs=inputs,
        input_names=names,
        rhs=rhs,
        lipschitz=lipschitz,
        tau=0.25,
        disturbance=(0.05, 0.05),
        sensor=sensor,
        predicates={
            "obstacle": (Box((1.8, 1.5), (2.2, 2.5)),),
            "pickup": (Box((0.25, 3.25), (0.75, 3.75)),),
            "dropoff": (Box((3.3, 0.3), (3.7, 0.7)),),
        },
        start=Box((1.0, 1.0), (1.3, 1.3)),
        formula="G !obstacle & GF pickup & GF dropoff",
        integration_steps=5,
    )


def example_unicycle() -> ControlProblem:
    """A unicycle ``(v cos th, v sin th, omega + w)`` with a periodic heading and tile colours."""
    inputs = tuple((v, om) for v in (0.0, 0.5) for om in (-1.0, 0.0, 1.0))
    names = tuple(f"v{v}_w{om}" for v, om in inputs)

    def rhs(x: Array, u: Array) -> Array:
        out = np.empty_like(x)
        out[:, 0] = u[:, 0] * np.cos(x[:, 2])
        out[:, 1] = u[:, 0] * np.sin(x[:, 2])
        out[:, 2] = u[:, 1]
        return out

    def lipschitz(u: Array) -> Array:
        L = np.zeros((len(u), 3, 3))
        L[:, 0, 2] = np.abs(u[:, 0])
        L[:, 1, 2] = np.abs(u[:, 0])
        return L

    return ControlProblem(
        name="example-unicycle",
        state_lb=(0.0, 0.0, -np.pi),
        state_ub=(3.0, 3.0, np.pi),
        eta=(0.25, 0.25, 2 * np.pi / 16),
        inputs=inputs,
        input_names=names,
        rhs=rhs,
        lipschitz=lipschitz,
        tau=0.4,
        disturbance=(0.01, 0.01, 0.05),
        sensor=TileSensor(
            ("plain", "green"), ((Box((0.0, 0.0), (1.0, 1.0)), 1), (Box((1.0, 0.0), (2.0, 0.5)), 1))
        ),
        predicates={
            "obstacle": (Box((1.4, 1.4), (1.6, 1.6)),),
            "goal": (Box((2.2, 2.2), (2.8, 2.8)),),
        },
        start=Box((0.4, 0.4, -0.15), (0.6, 0.6, 0.15)),
        formula="G !obstacle & F goal",
        periodic=(2,),
        integration_steps=8,
    )
