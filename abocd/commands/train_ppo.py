"""``abocd train-ppo``: train one PPO baseline on an environment of the suite."""

from __future__ import annotations

import argparse
import sys

from abocd.commands.common import (
    EXIT_OK,
    EXIT_USAGE,
    add_k_cycles_argument,
    add_quiet_argument,
    parse_env_kwargs,
)
from baselines.agents.ppo import POLICIES


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "train-ppo",
        help="train a PPO baseline (" + ", ".join(POLICIES) + ")",
        description=(
            "Train a PPO baseline on the colour-only observation with the certified "
            "controller's input set. Writes model.zip, config.json, training_log.csv (every "
            "training episode with its violations), training_summary.json and checkpoints/ to "
            "--out. 'privileged' also sees the task automaton's state, 'fullstate' the true state "
            "(the sanity row; neither is a fair competitor); 'shielded' is MaskablePPO on the "
            "colour history inside the certified safety shield for G !obstacle ('shielded-mlp': "
            "without the history); 'belief' is PPO on the knowledge set tracked from the "
            "colours; 'lagrangian' is PPO-Lagrangian on the colour history, trained in the cost "
            "mode (terminate_on_violation=False, violation_penalty=0 are added). Use "
            "--env-kwargs '{\"distance_shaping\": 1.0}' for potential-based distance shaping "
            "(discounted at PPO's gamma). The hyperparameters are the study's for the floor "
            "(wide-8env on ABoCD-PaperTiles-v0, the project's default elsewhere). "
            "A finished run with the same configuration in --out is reused."
        ),
    )
    p.add_argument("env_id", metavar="ENV_ID", help="e.g. ABoCD-Tiles-v0")
    p.add_argument("--policy", choices=POLICIES, default="mlp")
    p.add_argument("--timesteps", type=int, default=50_000, metavar="N")
    p.add_argument("--seed", type=int, default=0, metavar="S")
    p.add_argument("--out", required=True, metavar="DIR")
    add_k_cycles_argument(
        p, help="cycles a training episode needs to count as satisfied (logging only)"
    )
    p.add_argument("--env-kwargs", metavar="JSON", help="keyword arguments for gym.make")
    add_quiet_argument(p)
    p.add_argument("--no-cache", action="store_true", help="train even if --out has this run")
    p.set_defaults(func=handler)


def handler(args: argparse.Namespace) -> int:
    from baselines.agents.ppo import train_ppo, training_env_kwargs
    from baselines.evaluation.floor_hyper import floor_hyper

    try:
        hyper = floor_hyper(args.env_id, args.policy, args.timesteps)
        env_kwargs = training_env_kwargs(
            args.policy, parse_env_kwargs(args.env_kwargs), hyper.gamma
        )
        result = train_ppo(
            args.env_id,
            args.policy,
            args.timesteps,
            args.seed,
            args.out,
            env_kwargs=env_kwargs,
            hyper=hyper,
            progress=not args.quiet,
            k_cycles=args.k_cycles,
            use_cache=not args.no_cache,
        )
    except ValueError as err:
        print(f"abocd train-ppo: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    s = result.summary
    note = " (cached: nothing trained)" if result.cached else ""
    print(
        f"{args.policy} on {args.env_id}, seed {args.seed}: {s.timesteps} steps in "
        f"{s.wall_time_s:.1f} s{note}; {s.episodes} training episodes, "
        f"{s.violating_episodes} with a violation ({s.violation_steps} violating steps)"
    )
    print(f"model: {result.model_path}")
    return EXIT_OK
