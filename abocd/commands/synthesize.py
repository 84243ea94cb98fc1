"""``abocd synthesize``: abstraction, output-feedback synthesis, certificate, controller file.

Exit status: 0 iff a certified controller was written; 1 when the task is unrealizable, the
engine gave up (bound or timeout) or the certificate failed; 2 on bad input; 3 when the memory
limit was reached or the abstraction would need more ("unknown: memory limit").

``--timeout`` and ``--max-memory`` hold for the whole run (abstraction, automata, engine,
certificate): :func:`synthesis.pipeline.start_pipeline` runs it in a child process that is
killed at the deadline and whose resident set is capped (:mod:`synthesis.limits`).
"""

from __future__ import annotations

import argparse
import sys

from abocd.commands.common import (
    EXIT_FAIL,
    EXIT_OK,
    EXIT_USAGE,
    ConsoleProgress,
    InputError,
    add_limit_arguments,
    add_quiet_argument,
    env_kwargs_argument,
    limit_exit,
    make_problem,
    memory_cap,
)
from abocd_gym.fingerprint import layout_sha256

# the command-line flag of each option of the pipeline (for its error messages)
FLAGS = {
    "engine": "--engine",
    "knowledge": "--knowledge",
    "observation_boundary": "--observation-boundary",
    "encoding": "--encoding",
    "timeout_s": "--timeout",
    "max_memory": "--max-memory",
    "controller_path": "--out",
    "report_path": "--report",
}


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "synthesize",
        help="synthesize and certify an output-feedback controller for an environment",
        description=(
            "Abstract the environment's control problem, synthesize an output-feedback "
            "controller (Def. 5) on the abstraction, check it with the independent certificate "
            "and write it to a controller file. Exit 0 iff a certified controller was written."
        ),
    )
    p.add_argument("env_id", metavar="ENV_ID", help="environment id, e.g. ABoCD-PointTiles-v0")
    p.add_argument("--layout", metavar="F", help="layout TOML file or built-in layout name")
    p.add_argument(
        "--env-kwargs",
        type=env_kwargs_argument,
        default=None,
        metavar="JSON",
        help="extra keyword arguments for gymnasium.make, as a JSON object",
    )
    p.add_argument(
        "--engine",
        default=None,
        help="synthesis engine: knowledge (the default: knowledge-breakpoint game) or sat "
        "(bounded synthesis)",
    )
    p.add_argument(
        "--knowledge",
        choices=("auto", "exact", "hull"),
        default=None,
        help="knowledge engine only: exact knowledge sets, their box hulls (a sound "
        "over-approximation; a lost hull game is replayed exactly) or auto (hulls where a cell "
        "may read several colours; the default)",
    )
    add_limit_arguments(p)
    p.add_argument(
        "--eta",
        type=float,
        nargs="+",
        default=None,
        metavar="E",
        help="abstraction resolution per state dimension (default: the problem's)",
    )
    p.add_argument(
        "--observation-boundary",
        choices=("closed", "interior"),
        default=None,
        help=(
            "tile observations of a cell: 'closed' (a cell touching a tile along an edge may read "
            "its colour) or 'interior' (exact when the sensor reads half-open tiles); default: "
            "the problem's extra['observation_boundary'], else the abstraction's default (closed)"
        ),
    )
    p.add_argument("--out", required=True, metavar="FILE", help="controller file to write")
    p.add_argument(
        "--encoding",
        choices=("sparse", "tree", "dense"),
        default="sparse",
        help=(
            "how the file stores the controller: 'sparse' (the defined entries only; default), "
            "'tree' (exact decision trees over the observation coordinates, undefined entries "
            "as don't-cares) or 'dense' (the full table); the certificate checks the stored form"
        ),
    )
    p.add_argument("--report", metavar="REPORT.json", help="write the synthesis report here")
    add_quiet_argument(p)
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    from synthesis.pipeline import (
        PipelineError,
        ProblemOrigin,
        SynthesisOptions,
        check_target,
        start_pipeline,
        verdict_line,
    )

    cap = memory_cap(args)
    try:
        options = SynthesisOptions(
            **({"engine": args.engine} if args.engine else {}),
            knowledge=args.knowledge,
            observation_boundary=args.observation_boundary,
            encoding=args.encoding,
            timeout_s=args.timeout,
            max_memory=cap,
            show_progress=not args.quiet,
        )
        options.validate()  # bad options and targets before the environment is built
        check_target("controller_path", args.out)
        check_target("report_path", args.report)
        origin = ProblemOrigin.of_environment(
            args.env_id, args.env_kwargs, args.layout, hash_layout=layout_sha256
        )
        env, problem = make_problem(args.env_id, origin.layout, args.eta, origin.env_kwargs)
        env.close()
        job = start_pipeline(
            problem,
            options,
            controller_path=args.out,
            report_path=args.report,
            origin=origin,
            progress=ConsoleProgress(args.quiet),
            start_method="fork",  # the command line runs no other threads
        )
    except InputError as exc:
        print(f"abocd synthesize: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except PipelineError as exc:
        flag = FLAGS.get(exc.option, exc.option)
        print(f"abocd synthesize: error: {flag}: {exc}", file=sys.stderr)
        return EXIT_USAGE
    outcome = job.wait()
    if job.report_error is not None:
        print(f"abocd synthesize: cannot write the report: {job.report_error}", file=sys.stderr)
    if outcome.limits.status == "ok":
        if args.quiet:  # quiet drops the progress, not the answer
            print(verdict_line(outcome.verdict, outcome.report, outcome.controller_path))
        return EXIT_OK if outcome.certified else EXIT_FAIL
    return limit_exit("synthesize", outcome.limits, args.timeout, cap)
