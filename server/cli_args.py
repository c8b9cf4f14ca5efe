"""Argument types and exit codes shared by every ``taskstack`` subcommand."""

from __future__ import annotations

import argparse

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
