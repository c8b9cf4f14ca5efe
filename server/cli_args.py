"""Argument types and exit codes shared by every ``taskstack`` subcommand."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from taskstack.hlp.document import DocumentError, ProblemDocument, parse_documents

EXIT_OK = 0
EXIT_USAGE = 2  # bad input: a message names what is wrong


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


def documents_or_report(
    prog: str, path: str, data: Any
) -> tuple[list[ProblemDocument], bool] | None:
    """``parse_documents(data)``, or None after printing each invalid field to stderr."""
    try:
        return parse_documents(data)
    except DocumentError as err:
        print(f"{prog}: {path}: invalid problem document:", file=sys.stderr)
        for line in err.errors:
            print(f"  {line}", file=sys.stderr)
        return None
