"""Gymnasium environments of the ABoCD robot examples (Schmuck & Zareian, Figs. 1 and 2).

Importing the package registers the ids in :data:`ENV_IDS`::

    import gymnasium as gym
    import abocd_gym  # noqa: F401

    env = gym.make("ABoCD-Tiles-v0")
    problem = env.unwrapped.control_problem  # the same problem, for the synthesizer
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

#: id -> (one-line description, keyword arguments of TilesEnv)
ENV_IDS: dict[str, tuple[str, dict[str, object]]] = {
    "ABoCD-Tiles-v0": (
        "Fig. 1: unicycle on 4x4 coloured tiles, observes only the tile colour (Discrete)",
        {"layout": "tiles4x4", "sensor": "tiles"},
    ),
    "ABoCD-NoisyPosition-v0": (
        "Fig. 2: the same unicycle and task, observes its position with error <= epsilon (Box)",
        {"layout": "tiles4x4", "sensor": "noisy_position"},
    ),
    "ABoCD-PaperTiles-v0": (
        "Fig. 1 in the paper's form: the same unicycle, 0.5 m tiles (4x4 cells), edges and "
        "regions off the grid (49% ambiguous cells), tile colour only (Discrete)",
        {"layout": "paper4x4", "sensor": "tiles"},
    ),
    "ABoCD-HeadingHold-v0": (
        "the Tiles unicycle with a disturbed continuous heading (|w3| <= 0.05 rad/s), held on "
        "the quarter-turn lattice by an inner compass loop (error <= 2 deg), tile colour only",
        {
            "layout": "tiles4x4",
            "sensor": "tiles",
            "disturbance": [0.01, 0.01, 0.05],
            "heading_hold": {"gain": 2.0, "compass_error": 0.035},
        },
    ),
    "ABoCD-PointTiles-v0": (
        "small variant: point robot on 6x6 half-metre tiles, tile colour only (fast synthesis)",
        {"layout": "point3x3", "sensor": "tiles"},
    ),
    "ABoCD-PointNoisyPosition-v0": (
        "small variant: point robot on 8x8 half-metre tiles, noisy position with error <= epsilon",
        {"layout": "point4x4", "sensor": "noisy_position"},
    ),
}


def _register() -> None:
    for env_id, (_, kwargs) in ENV_IDS.items():
        if env_id in registry:
            continue
        register(
            id=env_id,
            # TilesEnv inside Gymnasium's TimeLimit at its episode_length (the layout's, or the
            # episode_length= keyword): the horizon follows a custom layout or keyword
            entry_point="abocd_gym.envs.tiles:make_tiles_env",
            kwargs=dict(kwargs),
            disable_env_checker=False,
        )


_register()

__all__ = ["ENV_IDS"]
