"""``abocd random-floor``: write the seeded random floor of a seed as a layout TOML file.

The floors of :mod:`abocd_gym.random_floors` (the benchmark ``scripts/bench_random_floors.py``
runs seeds 0-59): 6 m x 6 m, 0.5 m tiles, a colouring of a random kind, regions and pillar at
random, edges on or off the grid. The file takes ``--layout`` in every command::

    abocd random-floor 7 -o floor7.toml
    abocd synthesize ABoCD-Tiles-v0 --layout floor7.toml --timeout 60
"""

from __future__ import annotations

import argparse
import sys


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 0 or value >= 2**63:
        raise argparse.ArgumentTypeError(f"{value} is not a seed (0 <= seed < 2**63)")
    return value


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "random-floor",
        help="write a seeded random floor (layout TOML) for --layout",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("seed", type=_seed, metavar="SEED", help="a non-negative integer")
    p.add_argument("--output", "-o", metavar="FILE", help="write here instead of stdout")
    p.add_argument(
        "--summary", action="store_true", help="print what the seed drew (one line) on stderr"
    )
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from abocd_gym.random_floors import floor_text, random_floor
    from synthesis.controller.file_format import ControllerFileError, write_text_atomic

    floor = random_floor(args.seed)
    text = floor_text(floor)
    if args.summary:
        print(f"{floor.name}: {floor.description}", file=sys.stderr)
    if args.output:
        try:
            write_text_atomic(args.output, text)
        except (OSError, ControllerFileError) as exc:
            print(f"abocd random-floor: error: cannot write {args.output}: {exc}", file=sys.stderr)
            return 2
    else:
        sys.stdout.write(text)
    return 0
