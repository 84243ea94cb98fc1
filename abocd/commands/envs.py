"""``abocd envs``: list the registered environments, or describe and draw one."""

from __future__ import annotations

import argparse
import warnings


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "envs",
        help="list the registered environments, or describe / render one",
        description="Without ID: list the registered ids with a one-line description. "
        "With ID: print its control problem; --render saves a picture of its layout.",
    )
    p.add_argument("env_id", nargs="?", metavar="ID", help="an environment id, e.g. ABoCD-Tiles-v0")
    p.add_argument("--layout", help="a layout TOML file (default: the environment's own)")
    p.add_argument("--render", metavar="PNG", help="save a picture of the layout to this file")
    p.add_argument(
        "--grid", action="store_true", help="draw the default abstraction grid in the picture"
    )
    p.add_argument("--ansi", action="store_true", help="print the text map of the layout")
    p.set_defaults(func=handler)


def handler(args: argparse.Namespace) -> int:
    import gymnasium as gym

    import abocd_gym
    from abocd_gym.rendering import Renderer, ansi_map

    if not args.env_id:
        width = max(len(i) for i in abocd_gym.ENV_IDS)
        for env_id, (desc, _) in abocd_gym.ENV_IDS.items():
            print(f"{env_id:<{width}}  {desc}")
        return 0
    if args.env_id not in gym.registry:
        known = ", ".join(abocd_gym.ENV_IDS)
        print(f"unknown environment {args.env_id!r}; registered: {known}")
        return 2
    kwargs = {"layout": args.layout} if args.layout else {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make(args.env_id, **kwargs).unwrapped
    p = env.control_problem
    print(f"{args.env_id}: {abocd_gym.ENV_IDS.get(args.env_id, ('', None))[0]}")
    print(f"  layout       {env.layout.name} ({env.layout.source})")
    print(f"  robot        {env.model}, tau={p.tau}, disturbance={list(p.disturbance)}")
    print(
        "  inputs       "
        + ", ".join(f"{n}={list(u)}" for n, u in zip(p.input_names, p.inputs, strict=True))
    )
    from synthesis.problem import TileSensor

    if isinstance(p.sensor, TileSensor):
        print(
            f"  sensor       tile colour: {len(p.sensor.colours)} observations "
            f"({', '.join(p.sensor.colours)}), {len(p.sensor.tiles)} coloured tiles"
        )
    else:
        print(
            f"  sensor       noisy position: epsilon={p.sensor.epsilon}, measurement grid "
            f"eta={list(p.sensor.eta)} over {list(p.sensor.lb)} .. {list(p.sensor.ub)}"
        )
    print(
        f"  state box    {list(p.state_lb)} .. {list(p.state_ub)}, periodic dims {list(p.periodic)}"
    )
    print(f"  default eta  {list(p.eta)}")
    print(f"  start        {list(p.start.lo)} .. {list(p.start.hi)}")
    for prop, boxes in p.predicates.items():
        print(f"  {prop:<12} " + "; ".join(f"{list(b.lo)}..{list(b.hi)}" for b in boxes))
    print(f"  formula      {p.formula}")
    print(f"  episode      {env.episode_length} steps")
    if args.ansi:
        print(ansi_map(env.layout, None, resolution=min(float(p.eta[0]), 0.25)))
    if args.render:
        r = Renderer(env.layout)
        r.save_png(args.render, state=None, grid_eta=p.eta[:2] if args.grid else None)
        print(f"saved {args.render}")
    return 0
