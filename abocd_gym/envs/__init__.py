"""Environment classes of :mod:`abocd_gym`."""

from abocd_gym.envs.tiles import TilesEnv

__all__ = ["TilesEnv"]
