"""``abocd``: the command line that glues the synthesizer, the environments and the baselines."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from typing import NoReturn

# Subcommand modules under abocd.commands, in the order ``abocd --help`` lists them.
COMMANDS = (
    "envs",
    "random_floor",
    "abstract",
    "synthesize",
    "verify",
    "ltlsynt",
    "export",
    "train_ppo",
    "evaluate",
    "compare",
)

EXIT_USAGE = 2
EXIT_INTERNAL = 70
"""An unexpected exception (a bug; the traceback is printed): not 1, which reads as
"unrealizable" or "not certified" (70 is ``EX_SOFTWARE`` of sysexits.h)."""
EXIT_INTERRUPTED = 130

# the optional packages of the ``rl`` extra (pyproject.toml) and the hint for each
RL_PACKAGES = ("torch", "stable_baselines3", "sb3_contrib")


def _chosen_command(argv: Sequence[str]) -> str | None:
    """The module of the subcommand ``argv`` names (its first word), ``None`` when ``argv``
    starts with an option (``abocd --help ...``), is empty or names an unknown command: then
    every command is registered, for the full ``--help`` and argparse's own error message."""
    if not argv or argv[0].startswith("-"):  # --help, --version: every command
        return None
    name = argv[0].replace("-", "_")
    return name if name in COMMANDS else None


class OneLineErrorParser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line on stderr (exit 2), as every other
    bad input is: ``abocd synthesize: error: argument --timeout: ... (abocd synthesize --help
    lists the options)``."""

    def error(self, message: str) -> NoReturn:
        print(
            f"{self.prog}: error: {message} ({self.prog} --help lists the options)", file=sys.stderr
        )
        raise SystemExit(EXIT_USAGE)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The ``abocd`` parser with every subcommand, or only the module ``only`` (the others
    are not imported: start-up stays short)."""
    parser = OneLineErrorParser(
        prog="abocd",
        description="Certified output-feedback control versus learned control.",
    )
    from abocd import __version__

    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineErrorParser)
    for name in COMMANDS if only is None else (only,):
        try:
            module = importlib.import_module(f"abocd.commands.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"abocd.commands.{name}":
                raise
            continue
        module.register(sub)
    return parser


def _command_parser(
    parser: argparse.ArgumentParser, args: argparse.Namespace
) -> argparse.ArgumentParser:
    """The parser of the command ``args`` chose (``parser`` itself when there is none)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices.get(getattr(args, "command", None), parser)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    command = "?"
    try:
        parser = build_parser(_chosen_command(argv))
        args, extra = parser.parse_known_args(argv)
        if extra:  # named by the command's own parser, not by ``abocd``
            _command_parser(parser, args).error(f"unrecognized arguments: {' '.join(extra)}")
        command = getattr(args, "command", None) or "?"
        if not getattr(args, "func", None):
            parser.print_help()
            return EXIT_USAGE
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except RecursionError:
        print(
            f"abocd {command}: error: input nested too deeply (Python's recursion limit of "
            f"{sys.getrecursionlimit()} was reached while reading or processing it)",
            file=sys.stderr,
        )
        return EXIT_USAGE
    except Exception as exc:  # noqa: BLE001 - user errors: one line; the rest: a bug
        message = user_error(exc)
        if message is not None:
            print(f"abocd {command}: error: {message}", file=sys.stderr)
            return EXIT_USAGE
        import traceback

        traceback.print_exc()
        print(
            f"abocd {command}: internal error (a bug, please report it): "
            f"{type(exc).__name__}: {exc}; exit status {EXIT_INTERNAL}",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


def user_error(exc: BaseException) -> str | None:
    """A one-line message for the errors a user causes (an unknown environment id, a bad
    layout file, a missing optional package), ``None`` for anything else (a bug: the
    traceback is kept)."""
    module = type(exc).__module__
    missing = (getattr(exc, "name", None) or "").split(".")[0]
    if isinstance(exc, ModuleNotFoundError) and missing == "spot":
        return (
            "this needs Spot, which is not installed: pip install 'abocd[spot]' (spottl; "
            "wheels for Linux x86_64, elsewhere a source build)"
        )
    if isinstance(exc, ModuleNotFoundError) and missing in RL_PACKAGES:
        return (
            f"this needs {missing}, which is not installed: pip install 'abocd[rl]' (torch, "
            "stable-baselines3, sb3-contrib: the PPO baselines)"
        )
    if module.startswith("gymnasium.error"):
        import abocd_gym

        known = ", ".join(abocd_gym.ENV_IDS)
        return f"{str(exc).strip()} (the abocd environments: {known})"
    if type(exc).__name__ == "LayoutError" and module.startswith("abocd_gym"):
        return str(exc)
    return None


if __name__ == "__main__":
    sys.exit(main())
