"""``abocd export``: a controller file (JSON) written as AIGER, HOA Mealy or a plain table.

Observations and actions are integers; AIGER and HOA carry them as bit vectors (inputs
``y0, y1, ...`` = bits of the observation, outputs ``u0, u1, ...`` = bits of the action index),
so model checkers and hardware flows can take the controller. Undefined table entries (an
observation the closed loop cannot produce) stay out of the HOA and the table.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

FORMATS = ("aiger", "hoa", "table")


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "export",
        help="write a controller file as AIGER, HOA Mealy or a plain table",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("controller", metavar="CONTROLLER.json", help="from abocd synthesize")
    p.add_argument("--format", default="hoa", choices=FORMATS, help="output format (hoa)")
    p.add_argument("--output", "-o", metavar="FILE", help="write here instead of stdout")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from synthesis.controller.export import bit_names, to_aiger, to_hoa, to_table
    from synthesis.controller.file_format import ControllerFileError, load_controller

    try:
        cf = load_controller(args.controller)
    except ControllerFileError as exc:
        print(f"abocd export: error: {exc}", file=sys.stderr)
        return 2
    m = cf.mealy
    names = cf.problem.get("input_names") if isinstance(cf.problem, dict) else None
    n_actions = max(int(m.action.max(initial=0)) + 1, len(names or ()))
    ins, outs = bit_names("y", m.n_observations), bit_names("u", n_actions)
    if args.format == "aiger":
        text = to_aiger(m, ins, outs)
    elif args.format == "hoa":
        text = to_hoa(m, ins, outs, name=f"controller for {cf.formula}")
    else:
        text = to_table(m, action_names=list(names) if names else None)
    if args.output:
        out = Path(args.output)
        if not out.parent.is_dir():
            print(f"abocd export: error: directory {out.parent} does not exist", file=sys.stderr)
            return 2
        out.write_text(text)
        print(f"wrote {out} ({args.format})", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
