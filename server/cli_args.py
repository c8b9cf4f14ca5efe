"""Argument types, exit codes and the lazily filled parser shared by ``taskstack`` subcommands."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from taskstack.hlp.document import ProblemDocument

EXIT_OK = 0
EXIT_USAGE = 2  # bad input: a message names what is wrong


class LazyParser(argparse.ArgumentParser):
    """A subcommand's parser whose arguments (and the imports behind them) come on first use.

    ``taskstack --help`` lists every subcommand from its help line alone; only the subcommand
    being parsed, or asked for its own ``--help``, imports its module.

    Args:
        populate: called once with this parser, before it first parses or formats help; it
            adds the arguments and ``set_defaults(func=...)``. None: a plain parser.
    """

    def __init__(
        self, *args: Any, populate: Callable[[argparse.ArgumentParser], None] | None = None,
        **kwargs: Any,
    ) -> None:  # fmt: skip
        super().__init__(*args, **kwargs)
        self._populate = populate

    def populate(self) -> None:
        """Add the arguments now, if not done yet."""
        populate, self._populate = self._populate, None
        if populate is not None:
            populate(self)

    def parse_known_args(  # type: ignore[override]
        self, args: Sequence[str] | None = None, namespace: argparse.Namespace | None = None
    ) -> tuple[argparse.Namespace, list[str]]:
        self.populate()
        return super().parse_known_args(args, namespace)

    def format_help(self) -> str:
        self.populate()
        return super().format_help()

    def format_usage(self) -> str:
        self.populate()
        return super().format_usage()


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0 (NaN, inf, 0 and negatives are refused)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0.0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def read_json(path: str, what: str) -> tuple[Any, str | None]:
    """The JSON of file ``path`` (``-``: stdin), or None and why not (``what`` names it)."""
    try:
        if path == "-":
            text = sys.stdin.read()
        else:
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
    except OSError as err:
        return None, f"cannot read {what} {path}: {err.strerror}"
    try:
        return json.loads(text), None
    except json.JSONDecodeError as err:
        return None, f"{what} {path}: invalid JSON: {err}"


def write_metrics(metrics: dict[str, Any], dest: str | None, prog: str) -> bool:
    """Write ``metrics`` as JSON to ``dest`` (``-``: stdout, None: nowhere); False after
    printing why it could not be written (``prog`` names the command)."""
    if dest == "-":
        json.dump(metrics, sys.stdout, indent=2)
        sys.stdout.write("\n")
    elif dest:
        from pathlib import Path

        out = Path(dest)
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(json.dumps(metrics, indent=2) + "\n", encoding="utf-8")
        except OSError as err:
            print(f"{prog}: cannot write {out}: {err.strerror}", file=sys.stderr)
            return False
    return True


def documents_or_report(
    prog: str, path: str, data: Any
) -> tuple[list[ProblemDocument], bool] | None:
    """``parse_documents(data)``, or None after printing each invalid field to stderr."""
    from taskstack.hlp.document import DocumentError, parse_documents

    try:
        return parse_documents(data)
    except DocumentError as err:
        print(f"{prog}: {path}: invalid problem document:", file=sys.stderr)
        for line in err.errors:
            print(f"  {line}", file=sys.stderr)
        return None
