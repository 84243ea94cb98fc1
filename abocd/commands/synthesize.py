"""``abocd synthesize``: abstraction, output-feedback synthesis, certificate, controller file.

Exit status: 0 iff a certified controller was written; 1 when the task is unrealizable, the
engine gave up (bound or timeout) or the certificate failed; 2 on bad input.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from importlib import resources
from pathlib import Path
from typing import Any

EXIT_OK = 0
EXIT_FAIL = 1
EXIT_USAGE = 2


class InputError(ValueError):
    """Bad command-line input (unknown environment, layout, engine, eta, ...)."""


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
        type=parse_env_kwargs,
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
        "--timeout", type=float, default=None, metavar="S", help="synthesis time limit (s)"
    )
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
    p.add_argument("--report", metavar="REPORT.json", help="write the synthesis report here")
    p.add_argument("--quiet", "--no-progress", dest="quiet", action="store_true",
                   help="no progress display")
    p.set_defaults(func=main)


# --- shared with ``abocd verify`` -----------------------------------------------------------


def parse_env_kwargs(text: str) -> dict[str, Any]:
    """``--env-kwargs`` as an argparse ``type``: a JSON object (see ``train_ppo``'s parser)."""
    from abocd.commands.train_ppo import parse_env_kwargs as parse

    try:
        value = parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if value is None:
        raise argparse.ArgumentTypeError("--env-kwargs is empty; give a JSON object")
    return value


def console(quiet: bool = False) -> Any:
    """A rich console on stderr (``quiet``: prints nothing)."""
    from rich.console import Console

    return Console(stderr=True, quiet=quiet, highlight=False, soft_wrap=True)


def layout_hash(layout: str | None) -> str | None:
    """SHA-256 of the layout file (or of the built-in layout's text); ``None`` if none given."""
    from synthesis.controller.file_format import file_sha256

    if layout is None:
        return None
    p = Path(layout)
    if p.is_file():
        return file_sha256(p)
    res = resources.files("abocd_gym") / "layouts" / f"{p.name}.toml"
    if not p.suffix and res.is_file():
        import hashlib

        return hashlib.sha256(res.read_bytes()).hexdigest()
    return None


def make_problem(
    env_id: str,
    layout: str | None,
    eta: list[float] | None,
    env_kwargs: dict[str, Any] | None = None,
) -> tuple[Any, Any]:
    """``(env, problem)`` for ``env_id`` (with ``layout``), eta replaced when given."""
    import gymnasium

    import abocd_gym  # noqa: F401  (registers the environments)

    kwargs: dict[str, Any] = dict(env_kwargs or {})
    if layout is not None:
        kwargs["layout"] = layout
    try:
        env = gymnasium.make(env_id, **kwargs)
    except gymnasium.error.Error as exc:
        known = sorted(k for k in gymnasium.registry if k.startswith("ABoCD"))
        raise InputError(f"cannot make environment {env_id!r}: {exc}; known: {known}") from None
    except (ValueError, TypeError, OSError) as exc:
        raise InputError(f"cannot make environment {env_id!r} (layout {layout!r}): {exc}") from None
    problem = getattr(env.unwrapped, "control_problem", None)
    if problem is None:
        env.close()
        raise InputError(f"environment {env_id!r} poses no control_problem")
    if eta is not None:
        if len(eta) != problem.state_dim or any(not e > 0 for e in eta):
            env.close()
            raise InputError(
                f"--eta needs {problem.state_dim} positive values (one per state dimension), "
                f"got {eta}"
            )
        problem = dataclasses.replace(problem, eta=tuple(float(e) for e in eta))
    return env, problem


def abstract(problem: Any, progress: bool, options: dict[str, Any] | None = None) -> Any:
    """The finite abstraction of ``problem`` (``options``: keyword arguments of the abstraction)."""
    from synthesis.abstraction.problem_abstraction import abstract_problem

    return abstract_problem(problem, progress=progress, **(options or {}))


def abstraction_summary(system: Any, seconds: float) -> dict[str, Any]:
    meta = dict(getattr(system, "meta", {}) or {})
    out: dict[str, Any] = {
        "cells": int(system.n_states),
        "inputs": int(system.n_inputs),
        "observations": int(system.n_observations),
        "transitions": int(system.n_transitions),
        "seconds": round(float(seconds), 4),
    }
    for k, v in meta.items():
        if k not in out and isinstance(v, int | float | str | bool):
            out[k] = v
    return out


# --- the command ------------------------------------------------------------------------------


def run(args: argparse.Namespace) -> tuple[int, dict[str, Any]]:
    """The pipeline; returns ``(exit code, report)``. Raises :class:`InputError` on bad input."""
    from synthesis.certificate import certify
    from synthesis.controller.file_format import save_controller, write_json_atomic
    from synthesis.engines.registry import DEFAULT_ENGINE, ENGINES, synthesize

    con = console(args.quiet)
    progress = not args.quiet
    engine = args.engine or DEFAULT_ENGINE
    if engine not in ENGINES:
        raise InputError(f"unknown engine {engine!r}; known: {', '.join(sorted(ENGINES))}")
    if args.timeout is not None and not args.timeout > 0:
        raise InputError(f"--timeout must be positive, got {args.timeout}")
    out = Path(args.out)
    if not out.parent.is_dir():
        raise InputError(f"directory of --out {out} does not exist")
    if args.report and not Path(args.report).parent.is_dir():
        raise InputError(f"directory of --report {args.report} does not exist")

    t_start = time.perf_counter()
    layout = args.layout
    env_kwargs = dict(args.env_kwargs or {})
    if layout is None and "layout" in env_kwargs:
        layout = str(env_kwargs.pop("layout"))
    if layout is not None and Path(layout).is_file():
        layout = str(Path(layout).resolve())  # so that verify finds it from anywhere
    env, problem = make_problem(args.env_id, layout, args.eta, env_kwargs)
    env.close()
    report: dict[str, Any] = {
        "env_id": args.env_id,
        "layout": layout,
        "env_kwargs": env_kwargs,
        "problem": problem.name,
        "formula": problem.formula,
        "eta": list(problem.eta),
        "engine": engine,
        "timeout": args.timeout,
        "realizable": None,
        "certified": False,
        "controller_file": None,
    }

    con.print(f"[bold]abstraction[/] of {problem.name} (eta={tuple(problem.eta)}) ...")
    t0 = time.perf_counter()
    abs_options: dict[str, Any] = {}
    boundary = args.observation_boundary or (problem.extra or {}).get("observation_boundary")
    if boundary is not None:
        abs_options["observation_boundary"] = str(boundary)
    report["abstraction_options"] = abs_options
    system = abstract(problem, progress, abs_options)
    report["abstraction"] = abstraction_summary(system, time.perf_counter() - t0)
    a = report["abstraction"]
    con.print(
        f"  {a['cells']} cells, {a['inputs']} inputs, {a['observations']} observations, "
        f"{a['transitions']} transitions in {a['seconds']:.2f} s"
    )
    digest = system.digest()
    report["system_digest"] = digest

    con.print(f"[bold]synthesis[/] with engine {engine!r} for {problem.formula} ...")
    t0 = time.perf_counter()
    result = synthesize(
        system, problem.formula, engine=engine, timeout=args.timeout, progress=progress
    )
    syn_seconds = time.perf_counter() - t0
    engine_report = dict(result.report)
    for key in ("automaton_states", "product_states", "controller_states"):
        report[key] = engine_report.get(key)
    if report["product_states"] is None:  # the knowledge engine counts product pairs
        report["product_states"] = engine_report.get("product_pairs")
    if report["controller_states"] is None and result.mealy is not None:
        report["controller_states"] = int(result.mealy.n_states)
    report["synthesis_seconds"] = round(float(engine_report.get("seconds", syn_seconds)), 4)
    report["engine_report"] = engine_report
    report["realizable"] = result.realizable

    code = EXIT_FAIL
    if result.realizable is True and result.mealy is not None:
        con.print(
            f"  realizable: controller with {result.mealy.n_states} memory states "
            f"({report['synthesis_seconds']:.2f} s)"
        )
        con.print("[bold]certificate[/] (closed loop x Spot emptiness) ...")
        cert = certify(system, result.mealy, problem.formula)
        summary = cert.summary()
        summary["blocked"] = summary["blocked"][:10]
        report["certificate"] = summary
        report["certified"] = bool(cert.ok)
        con.print(f"  {cert.reason} ({cert.seconds:.2f} s)")
        if cert.ok:
            report["seconds"] = round(time.perf_counter() - t_start, 4)
            problem_info = {
                "env_id": args.env_id,
                "layout": layout,
                "layout_sha256": layout_hash(layout),
                "env_kwargs": env_kwargs,
                "eta": list(problem.eta),
                "abstraction_options": abs_options,
                "name": problem.name,
                "n_observations": int(system.n_observations),
                "n_inputs": int(system.n_inputs),
                "input_names": list(problem.input_names),
            }
            report["controller_file"] = str(out)
            save_controller(
                out,
                result.mealy,
                problem_info=problem_info,
                system_digest=digest,
                formula=problem.formula,
                report=report,
            )
            code = EXIT_OK
            con.print(f"[green]certified controller written to {out}[/]")
        else:
            con.print("[red]the certificate does not hold; no controller written[/]")
    elif result.realizable is False:
        con.print("[red]unrealizable[/]: no output-feedback controller exists on this abstraction")
    else:
        why = (
            engine_report.get("reason")
            or engine_report.get("stopped")
            or engine_report.get("status")
            or "bound or timeout"
        )
        con.print(f"[yellow]unknown[/]: the engine stopped before an answer ({why})")
    report["seconds"] = round(time.perf_counter() - t_start, 4)
    if args.report:
        write_json_atomic(args.report, report)
        con.print(f"report written to {args.report}")
    return code, report


def main(args: argparse.Namespace) -> int:
    from synthesis.controller.file_format import ControllerFileError

    try:
        code, _ = run(args)
    except InputError as exc:
        print(f"abocd synthesize: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except ControllerFileError as exc:
        print(f"abocd synthesize: error: {exc}", file=sys.stderr)
        return EXIT_FAIL
    except ValueError as exc:  # bad layout, formula, abstraction parameters ...
        print(f"abocd synthesize: error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_USAGE
    return code
