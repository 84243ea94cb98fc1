"""What several subcommands share: exit codes, bad input, shared options, limits, the problem.

Not a subcommand itself. A command module imports from here and from the libraries, never from
another command module.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rich.console import Console

    from synthesis.limits import Limited
    from synthesis.pipeline import ProgressEvent
    from synthesis.problem import ControlProblem

EXIT_OK = 0
EXIT_FAIL = 1
EXIT_USAGE = 2
EXIT_MEMORY = 3


class InputError(ValueError):
    """Bad command-line input (unknown environment, layout, engine, eta, ...)."""


# --- options ----------------------------------------------------------------------------------


def add_quiet_argument(p: argparse.ArgumentParser) -> None:
    """``--quiet`` (alias ``--no-progress``): no progress display; read as ``args.quiet``."""
    p.add_argument(
        "--quiet", "--no-progress", dest="quiet", action="store_true", help="no progress display"
    )


def _memory_arg(text: str) -> int:
    from synthesis.limits import parse_memory

    try:
        return parse_memory(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


MAX_TIMEOUT = 1e9
"""The largest ``--timeout`` in seconds (about 31 years; ``abocd ltlsynt`` takes the same):
above ``threading.TIMEOUT_MAX`` a wait raises ``OverflowError`` and nothing is limited."""


def timeout_arg(text: str) -> float:
    """``--timeout``: a finite number of seconds in ``(0, MAX_TIMEOUT]`` (``inf``, ``nan`` and
    ``1e300`` are refused: a timer thread cannot wait that long)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--timeout {text!r} is not a number") from None
    if not (math.isfinite(value) and 0 < value <= MAX_TIMEOUT):
        raise argparse.ArgumentTypeError(
            f"--timeout must be a finite positive number of seconds, at most {MAX_TIMEOUT:g}; "
            f"got {text}"
        )
    return value


def add_k_cycles_argument(
    p: argparse.ArgumentParser,
    help: str = "accepting visits an episode needs to be satisfied (default %(default)s)",
) -> None:
    """``--k-cycles K``: how many accepting visits make an episode satisfied."""
    from abocd_gym.info import DEFAULT_K_CYCLES  # not at import: abocd ltlsynt stays light

    p.add_argument("--k-cycles", type=int, default=DEFAULT_K_CYCLES, metavar="K", help=help)


def add_limit_arguments(p: argparse.ArgumentParser) -> None:
    """``--timeout`` and ``--max-memory``: limits of the whole command."""
    p.add_argument(
        "--timeout",
        type=timeout_arg,
        default=None,
        metavar="S",
        help="wall-clock limit of the whole command in seconds (abstraction, automata, engine, "
        "certificate); at the limit the verdict is 'unknown: timeout' (exit 1)",
    )
    p.add_argument(
        "--max-memory",
        type=_memory_arg,
        default=None,
        metavar="SIZE",
        help="memory limit on the resident set (RAM in use, not reserved address space), e.g. "
        "4G or 500M (default: 60%% of the machine's memory, at most 8G); beyond it the "
        "verdict is 'unknown: memory limit' (exit 3), with the resident set it reached",
    )


def memory_cap(args: argparse.Namespace) -> int:
    """``--max-memory``, else :func:`synthesis.limits.default_max_memory`."""
    from synthesis.limits import default_max_memory

    cap = getattr(args, "max_memory", None)
    return int(cap) if cap is not None else default_max_memory()


def parse_env_kwargs(text: str | None) -> dict[str, Any] | None:
    """``--env-kwargs`` as a dict (a JSON object; ``None`` when empty), ``ValueError`` naming
    the problem."""
    if not text:
        return None
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"--env-kwargs is not JSON: {err.msg}") from None
    if not isinstance(value, dict):
        raise ValueError('--env-kwargs must be a JSON object, e.g. \'{"layout": "tiles4x4"}\'')
    return value


def env_kwargs_argument(text: str) -> dict[str, Any]:
    """``--env-kwargs`` as an argparse ``type``: a JSON object."""
    try:
        value = parse_env_kwargs(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if value is None:
        raise argparse.ArgumentTypeError("--env-kwargs is empty; give a JSON object")
    return value


def console(quiet: bool = False) -> Console:
    """A rich console on stderr (``quiet``: prints nothing)."""
    from rich.console import Console

    return Console(stderr=True, quiet=quiet, highlight=False, soft_wrap=True)


# how a display sets off the title of a progress message, by its kind
STYLES = {"start": "bold", "success": "green", "failure": "red", "unknown": "yellow"}


class ConsoleProgress:
    """The pipeline's progress messages on a rich console on stderr (nothing when ``quiet``)."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self._console: Console | None = None  # made on the first message (in the child)

    def __call__(self, event: ProgressEvent) -> None:
        from rich.markup import escape

        if self._console is None:
            self._console = console(self.quiet)
        con = self._console
        style = STYLES.get(event.kind)
        if event.title and style:
            rest = escape(event.message[len(event.title) :])
            con.print(f"[{style}]{escape(event.title)}[/]{rest}")
        else:
            con.print(escape(event.message))


# --- the problem ------------------------------------------------------------------------------


def make_problem(
    env_id: str,
    layout: str | None,
    eta: list[float] | None,
    env_kwargs: dict[str, Any] | None = None,
    eta_from: str = "--eta",
) -> tuple[Any, ControlProblem]:
    """``(env, problem)`` for ``env_id`` (with ``layout``), eta replaced when given
    (``eta_from`` names where it came from, for the error message)."""
    import gymnasium

    import abocd_gym  # noqa: F401  (registers the environments)

    kwargs: dict[str, Any] = dict(env_kwargs or {})
    if layout is not None:
        kwargs["layout"] = layout
        if Path(layout).is_dir():
            raise InputError(f"--layout {layout} is a directory, not a layout file")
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
        if len(eta) != problem.state_dim or any(not (math.isfinite(e) and e > 0) for e in eta):
            env.close()
            raise InputError(
                f"{eta_from} needs {problem.state_dim} positive finite values (one per state "
                f"dimension of {env_id}), got {list(eta)}"
            )
        problem = dataclasses.replace(problem, eta=tuple(float(e) for e in eta))
    try:
        check_grid_spacing(problem, problem.eta)
    except ValueError as exc:
        env.close()
        where = eta_from if eta is not None else "the environment's eta"
        if eta is None and layout is not None:
            where = "the layout's [robot] eta"
        raise InputError(f"{where}: {exc}") from None
    return env, problem


def check_grid_spacing(problem: ControlProblem, eta: float | Sequence[float]) -> None:
    """``ValueError`` naming the dimension when ``eta`` (one value or one per state
    dimension) gives no usable grid over the problem's bounds: not positive and finite,
    coarser than SCOTS's rounding allows, or finer than any grid can address
    (:func:`synthesis.abstraction.grid.check_spacing`); nothing is allocated."""
    from synthesis.abstraction.grid import check_spacing

    values = [float(v) for v in (eta if isinstance(eta, list | tuple) else [eta])]
    if len(values) == 1:
        values *= problem.state_dim
    if len(values) != problem.state_dim:
        raise ValueError(f"needs {problem.state_dim} values, got {len(values)}")
    for i, e in enumerate(values):
        check_spacing(i, problem.state_lb[i], problem.state_ub[i], e)


# --- limits -----------------------------------------------------------------------------------


def limit_exit(
    command: str,
    lim: Limited,
    timeout: float | None,
    cap: int,
    usage_errors: tuple[type[BaseException], ...] = (InputError,),
) -> int:
    """Print the verdict of a computation that did not end with a value (``lim.status`` not
    ``"ok"``) and return the command's exit code. A memory refusal of the abstraction is the
    memory verdict; ``usage_errors`` and other ``ValueError``\\ s are bad input (exit 2); an
    error of another kind is a bug and is raised again, with its traceback."""
    from synthesis.abstraction.errors import AbstractionTooLarge
    from synthesis.controller.file_format import ControllerFileError
    from synthesis.limits import format_bytes

    stage = lim.stage or "start"
    if lim.status == "error":
        exc = lim.error
        if isinstance(exc, AbstractionTooLarge):
            print(f"abocd {command}: unknown: memory limit: {exc}", file=sys.stderr)
            return EXIT_MEMORY
        if isinstance(exc, usage_errors):
            print(f"abocd {command}: error: {exc}", file=sys.stderr)
            return EXIT_USAGE
        if isinstance(exc, ControllerFileError):
            print(f"abocd {command}: error: {exc}", file=sys.stderr)
            return EXIT_FAIL
        if isinstance(exc, ValueError):  # bad layout, formula, abstraction parameters ...
            print(f"abocd {command}: error: {type(exc).__name__}: {exc}", file=sys.stderr)
            return EXIT_USAGE
        assert exc is not None
        raise exc  # a bug: keep its traceback
    if lim.status == "timeout":
        print(
            f"abocd {command}: unknown: timeout after {timeout:g} s (in {stage})", file=sys.stderr
        )
        return EXIT_FAIL
    if lim.status == "memory":
        # the detail names the resident set and the cap (or the address-space backstop)
        peak = format_bytes(lim.peak_rss_bytes)
        why = (
            f": {lim.detail}"
            if lim.detail
            else f" of {format_bytes(cap)} reached (resident peak {peak})"
        )
        print(f"abocd {command}: unknown: memory limit{why} (in {stage})", file=sys.stderr)
        return EXIT_MEMORY
    print(
        f"abocd {command}: unknown: the computation ended without an answer ({lim.detail}, "
        f"in {stage})",
        file=sys.stderr,
    )
    return EXIT_MEMORY if "memory" in lim.detail else EXIT_FAIL


def run_within_limits(
    command: str,
    runner: Callable[[argparse.Namespace], tuple[int, dict[str, Any]]],
    args: argparse.Namespace,
    usage_errors: tuple[type[BaseException], ...] = (InputError,),
) -> tuple[int, dict[str, Any] | None]:
    """``runner(args) -> (code, result)`` in a child process under ``args.timeout`` and
    ``args.max_memory`` (:func:`synthesis.limits.run_limited`, forked: the command line runs
    no other threads); the verdicts of the limits and bad input are printed here (see
    :func:`limit_exit`). Returns ``(code, result or None)``."""
    from synthesis.limits import run_limited

    cap = memory_cap(args)
    args.max_memory = cap
    timeout = getattr(args, "timeout", None)
    lim = run_limited(
        runner, args, timeout=None if timeout is None else timeout + 0.25, max_memory=cap
    )
    if lim.status == "ok":
        return lim.value
    return limit_exit(command, lim, timeout, cap, usage_errors), None
