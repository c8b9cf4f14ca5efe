"""Typed references to the rows and bounds of a hierarchical problem.

A conflict report names *which* hard constraints contradict each other. Instead of strings
that callers would parse back, every such constraint is a :class:`RowRef`: the block it belongs
to and its index there. ``str(ref)`` is the document's spelling (``hard[3]``, ``bounds[0]``),
used only at the edges (JSON, messages).
"""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple


class Block(StrEnum):
    """Where a hard constraint comes from."""

    HARD = "hard"  # a row of problem.hard
    BOUNDS = "bounds"  # the box x_lb ≤ x ≤ x_ub of variable i (either side)
    RATE_BOUNDS = "rate_bounds"  # the rate box of variable i
    X_LB = "x_lb"  # the lower side of the folded box of variable i
    X_UB = "x_ub"  # the upper side of the folded box of variable i


class RowRef(NamedTuple):
    """One hard row or bound: ``block`` and the index inside it."""

    block: Block
    index: int

    def __str__(self) -> str:
        return f"{self.block.value}[{self.index}]"
