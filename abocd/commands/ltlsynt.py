"""``abocd ltlsynt``: plain LTL realizability (SYNTCOMP style) with the bounded-synthesis engine.

Prints ``REALIZABLE``, ``UNREALIZABLE`` or ``UNKNOWN`` on stdout. Exit status: 0 on a decided
verdict, 1 on ``UNKNOWN`` (timeout or state bound), 2 on bad input (a formula that does not
parse, an unknown or doubly assigned proposition).
"""

from __future__ import annotations

import argparse
import json
import sys

EXIT_DECIDED = 0
EXIT_UNKNOWN = 1
EXIT_USAGE = 2


def _names(text: str) -> list[str]:
    return [p.strip() for p in text.split(",") if p.strip()]


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "ltlsynt",
        help="decide LTL realizability (inputs: environment, outputs: Mealy system)",
        description=(
            "Decide whether an LTL formula is realizable by a Mealy machine that reads the "
            "input propositions and sets the output propositions; unrealizability is shown by "
            "a Moore strategy of the environment for the negation (bounded synthesis, SAT)."
        ),
    )
    p.add_argument("--formula", "-f", required=True, metavar="F", help="LTL formula (Spot syntax)")
    p.add_argument("--ins", default="", metavar="A,B", help="input propositions (environment)")
    p.add_argument("--outs", default="", metavar="C", help="output propositions (system)")
    p.add_argument(
        "--engine", default="sat", choices=("sat", "knowledge"),
        help="'sat': bounded synthesis (system and dual environment); 'knowledge': exact game",
    )
    p.add_argument("--timeout", type=float, default=None, metavar="S", help="time limit (s)")
    p.add_argument("--max-states", type=int, default=64, metavar="N", help="largest model size")
    p.add_argument("--report", metavar="REPORT.json", help="write the engine's report here")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from synthesis.automata.ltl import FormulaError
    from synthesis.engines.ltlsynt.solve import ltlsynt

    ins, outs = _names(args.ins), _names(args.outs)
    try:
        if args.max_states < 1:
            raise ValueError("--max-states must be at least 1")
        if args.timeout is not None and args.timeout <= 0:
            raise ValueError("--timeout must be positive")
        result = ltlsynt(
            args.formula, ins, outs, engine=args.engine, timeout=args.timeout,
            max_states=args.max_states,
        )
    except (FormulaError, ValueError) as exc:
        print(f"abocd ltlsynt: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    if args.report:
        with open(args.report, "w") as fh:
            json.dump(result.report, fh, indent=1)
    if result.realizable is True:
        print("REALIZABLE")
        return EXIT_DECIDED
    if result.realizable is False:
        print("UNREALIZABLE")
        return EXIT_DECIDED
    print("UNKNOWN")
    return EXIT_UNKNOWN
