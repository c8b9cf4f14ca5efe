"""``taskstack`` command line: a table of subcommands, each imported only when it runs.

``taskstack --help`` imports no numerical package; ``taskstack solve`` loads the solver,
``taskstack verify`` only numpy and the verifier. Packages add subcommands through the entry
point group ``taskstack.commands`` (``bench``: benchmarks/cli.py).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from importlib import import_module

from taskstack.server.cli_args import EXIT_USAGE, LazyParser

COMMANDS_GROUP = "taskstack.commands"  # entry points adding sub-commands (parsers → func)


@dataclass(frozen=True)
class Command:
    """A subcommand: ``module.add_arguments(parser)`` adds its arguments and its ``func``."""

    module: str
    add_arguments: str
    help: str


COMMANDS: dict[str, Command] = {
    "solve": Command(
        "taskstack.server.solve_cli",
        "add_solve_arguments",
        "solve a problem document (or a JSON array of them)",
    ),
    "run": Command(
        "taskstack.server.sim.cli",
        "add_run_arguments",
        "simulate a preset or a preset/stack file (--headless: as fast as possible)",
    ),
    "serve": Command(
        "taskstack.server.serve", "add_serve_arguments", "run the live session: REST API + 3D scene"
    ),
    "replay": Command(
        "taskstack.server.replay_cli",
        "add_replay_arguments",
        "the metrics (and plots) of a recorded run (the page's Record)",
    ),
    "verify": Command(
        "taskstack.server.verify_cli",
        "add_verify_arguments",
        "check the certificates of `taskstack solve --certificate` output",
    ),
    "sweep": Command(
        "taskstack.server.sweep.cli",
        "add_sweep_arguments",
        "run a spec's cells (headless runs or raw problems) locally or on Ray: table, summary",
    ),
}


def _add_arguments(command: Command, parser: argparse.ArgumentParser) -> None:
    getattr(import_module(command.module), command.add_arguments)(parser)


def build_parser() -> argparse.ArgumentParser:
    """The ``taskstack`` parser; a subcommand's arguments are added when it is parsed."""
    parser = argparse.ArgumentParser(
        prog="taskstack",
        description="Strictly hierarchical task specifications solved as one weighted LP.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=LazyParser)
    for name, command in COMMANDS.items():
        sub.add_parser(name, help=command.help, populate=partial(_add_arguments, command))
    from importlib.metadata import entry_points

    for ep in entry_points(group=COMMANDS_GROUP):  # e.g. `bench` (benchmarks/cli.py)
        ep.load()(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` (default: the process's) and run the subcommand; its exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)  # argparse exits with 2 on bad usage
    func = getattr(args, "func", None)
    if func is None:
        parser.error(f"unknown command {args.command}")
        return EXIT_USAGE
    return int(func(args))


if __name__ == "__main__":
    sys.exit(main())
